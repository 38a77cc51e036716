# encircle::sim_camera_core — the simulated camera without DDS: textured room, target, ArUco
# markers and robot boxes rendered by per-plane homography warps, with per-pixel ground truth and
# realism knobs (seed 000 §III-A, §IV).
encircle_add_library(NAME sim_camera_core
  SOURCES
    src/scene.cpp
    src/texture.cpp
    src/renderer.cpp
    src/encoding.cpp
  PUBLIC_DEPS encircle::core encircle::geometry Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_aruco)
# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME sim_camera SOURCES src/sim_camera_component.cpp
  DEPS encircle::sim_camera_core encircle::dds_geometry)
# The rendered rectified stereo pair (issue 11): balls and markers, left/right images + camera_info.
encircle_add_component(NAME sim_stereo_camera SOURCES src/sim_stereo_camera_component.cpp
  DEPS encircle::sim_camera_core encircle::dds_geometry)
