encircle_add_test(NAME test_target_estimator
  SOURCES test_geometric_median.cpp test_target_estimator.cpp
  DEPS encircle::target_estimator_core)
