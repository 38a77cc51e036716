# encircle::coslam_core — the CoSLAM back-end (seed 000 §III-A; Zou & Tan, TPAMI 2013):
# multi-view geometry, bundle adjustment (Ceres), map-point classification, multi-camera
# initialisation with AR-tag scale and world frame, tracking and mapping pipeline.
# Plain C++ on Eigen / OpenCV / Ceres; no DDS.
encircle_add_library(NAME coslam_core
  SOURCES
    src/geometry.cpp
    src/bundle_adjustment.cpp
    src/map.cpp
    src/initializer.cpp
  PUBLIC_DEPS encircle::core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d opencv_aruco Ceres::ceres)
# Component binding (DDS) is added by the runtime integration.
