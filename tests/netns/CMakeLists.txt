# The multi-host testbed (tools/testbed, docs/network.md):
#   test_faults  the faults file: schema, file:line diagnostics, the burst/cut schedule (no root)
#   test_netns   namespaces on an isolated LAN, nftables loss / cut / bandwidth cap on real
#                packets, the stale sweep, and `encircle launch --all --netns` running the
#                two-robot orbit (root only: skipped with a message otherwise)
encircle_add_test(NAME test_faults SOURCES test_faults.cpp DEPS encircle::testbed encircle::test_common)
encircle_add_test(NAME test_netns SOURCES test_netns.cpp
  DEPS encircle::testbed encircle::metrics_core encircle::test_support nlohmann_json::nlohmann_json
  TIMEOUT 900 LABELS "simulation")
target_compile_definitions(test_netns PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_netns encircle)
