encircle_add_test(NAME test_stereo_metrics SOURCES test_stereo_metrics.cpp
  DEPS encircle::stereo_metrics_core)
