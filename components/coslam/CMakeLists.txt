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
    src/scale.cpp
    src/scale_correction.cpp
    src/moving_region.cpp
    src/options.cpp
    src/tracking.cpp
    src/classification.cpp
    src/local_mapping.cpp
    src/mapping.cpp
    src/unify.cpp
    src/outputs.cpp
    src/coslam.cpp
  PUBLIC_DEPS encircle::core encircle::geometry encircle::feature_tracker_core encircle::marker_detector
    Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d Ceres::ceres)
# Component binding (DDS). The evaluation against ground truth (world_sim + sim_camera) is
# evaluation/coslam_eval: robot-side code does not depend on the simulation.
encircle_add_component(NAME coslam SOURCES src/coslam_component.cpp
  DEPS encircle::coslam_core encircle::dds_geometry encircle::image_decode encircle::feature_tracker_msg)
