# encircle::geometry — the shared vocabulary of robots, cameras and the world (no DDS, no
# simulation): planar poses and twists, the camera mount, the one camera model (ROS camera_info:
# K, D, R, P, size) with distortion and its camera_info YAML files, the stereo pair (two models +
# extrinsics, rectification maps, stereo.yaml), the target, AR tags, the room.
# Eigen in the headers; OpenCV (distortion) and yaml-cpp (files) only in the sources.
# Frame conventions: README.md.
encircle_add_library(NAME geometry
  SOURCES
    src/camera_model.cpp
    src/camera_info_yaml.cpp
    src/stereo_pair.cpp
    src/ar_tag.cpp
  PUBLIC_DEPS encircle::core Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_calib3d yaml-cpp)
