# Deployment-level tests: every shipped manifest validates; closed-loop simulations through the
# real `encircle launch --all` (a process per host, lockstep clock), judged from summary.json.
encircle_add_test(NAME test_deployments SOURCES test_deployments.cpp
  DEPS encircle::components encircle::test_support)
encircle_add_test(NAME test_closed_loop SOURCES test_closed_loop.cpp
  DEPS encircle::metrics_core encircle::test_support TIMEOUT 900 LABELS "simulation")
target_compile_definitions(test_closed_loop PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_closed_loop encircle)
# Seed 001 §11 through the deployment (quantization only, holonomic camera, 1 and 3 targets).
encircle_add_test(NAME test_stereo_nbv SOURCES test_stereo_nbv.cpp
  DEPS encircle::io encircle::test_support TIMEOUT 300 LABELS "simulation")
target_compile_definitions(test_stereo_nbv PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_stereo_nbv encircle)
