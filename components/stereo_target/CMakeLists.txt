# stereo_target: target detection in a rectified stereo pair (seed 001 §8: coloured balls by HSV
# threshold + Hough circles, ArUco markers with sub-pixel corners, correspondence on the same
# rectified row), then triangulation with the full covariance model of components/stereo and the
# transformation to world with the rig's pose (§9). The core knows no DDS; the component binds it.
encircle_add_library(NAME stereo_target_core
  SOURCES src/detector.cpp src/pose_history.cpp src/pair_targets.cpp
  PUBLIC_DEPS encircle::core encircle::stereo_core Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_aruco)

encircle_add_component(NAME stereo_target SOURCES src/stereo_target_component.cpp
  DEPS encircle::stereo_target_core encircle::camera_core encircle::dds_geometry)
