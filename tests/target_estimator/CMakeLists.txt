encircle_add_test(NAME test_target_estimator
  SOURCES test_geometric_median.cpp test_target_estimator.cpp test_acquisition.cpp
  DEPS encircle::target_estimator_core)

# The binding on topics, through the harness: a hand-worked batch, bad batches counted by kind,
# LOST without batches.
encircle_add_test(NAME test_target_estimator_component SOURCES test_target_estimator_component.cpp
  DEPS encircle::target_estimator_component encircle::test_harness)
