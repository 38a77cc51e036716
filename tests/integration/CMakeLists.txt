# Deployment-level tests: every shipped manifest validates; closed-loop simulations through the
# real `encircle launch --all` (a process per host, lockstep clock), judged from summary.json.
encircle_add_test(NAME test_deployments SOURCES test_deployments.cpp
  DEPS encircle::components encircle::test_support)
encircle_add_test(NAME test_closed_loop SOURCES test_closed_loop.cpp
  DEPS encircle::metrics_core encircle::test_support TIMEOUT 900 LABELS "simulation")
target_compile_definitions(test_closed_loop PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_closed_loop encircle)
