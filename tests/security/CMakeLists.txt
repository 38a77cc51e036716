# DDS Security generated from the manifest (docs/security.md): the files `encircle security init`
# writes, and secured runs on loopback — what gets through and what is refused, and why (the log).
encircle_add_test(NAME test_security SOURCES test_security.cpp
  DEPS encircle::security encircle::components encircle::metrics_core encircle::test_support
  TIMEOUT 600 LABELS "simulation")
target_compile_definitions(test_security PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_security encircle)
