# encircle experiment (tools/experiment, docs/network.md "QoS experiments"):
#   test_experiment  the spec (schema, file:line diagnostics), the sweep's points, a run's derived
#                    manifest / profiles / faults files, results.csv and index.html from run folders
#   test_experiment_sweep  `encircle experiment` end to end: a short two-point sweep on loopback
#                    with XmitLossiness (netns sweeps: tests/netns)
encircle_add_test(NAME test_experiment SOURCES test_experiment.cpp
  DEPS encircle::experiment encircle::metrics_core encircle::testbed encircle::dds)
encircle_add_test(NAME test_experiment_sweep SOURCES test_experiment_sweep.cpp
  DEPS encircle::test_support TIMEOUT 300 LABELS "simulation")
target_compile_definitions(test_experiment_sweep PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(test_experiment_sweep encircle)
