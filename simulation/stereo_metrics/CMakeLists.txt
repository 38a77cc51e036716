# stereo_metrics — what a stereo next-best-view run is judged by (issue 11, seed 001 §11-13): per
# iteration the fused error and NEES of every target against ground truth, the single-view errors,
# targets in view and distances; summary.json and stereo_metrics.csv. The orbit's metrics
# (simulation/metrics) are untouched. The core knows no DDS.
encircle_add_library(NAME stereo_metrics_core
  SOURCES src/stereo_metrics.cpp src/stereo_report.cpp
  PUBLIC_DEPS encircle::core encircle::geometry encircle::io Eigen3::Eigen
  PRIVATE_DEPS encircle::metrics_core)

encircle_add_component(NAME stereo_metrics SOURCES src/stereo_metrics_component.cpp
  DEPS encircle::stereo_metrics_core)
