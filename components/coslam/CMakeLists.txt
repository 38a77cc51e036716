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
    src/coslam.cpp
    src/mapping.cpp
  PUBLIC_DEPS encircle::core encircle::feature_tracker_core Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d opencv_aruco Ceres::ceres)
# Component binding (DDS) is added by the runtime integration.

# encircle::coslam_eval — the evaluation against ground truth on a rendered, scripted sequence
# (world_sim + sim_camera, no DDS). Kept out of the core so the core does not depend on the
# simulation; built only when those folders are part of the build (simulation/ is configured
# after components/, so this tests the folder list, not the targets).
set(_coslam_sim_ok ON)
foreach(_dir sim_camera world_sim)
  if(NOT EXISTS "${PROJECT_SOURCE_DIR}/simulation/${_dir}/CMakeLists.txt" OR
     (ENCIRCLE_ONLY_DIRS AND NOT _dir IN_LIST ENCIRCLE_ONLY_DIRS))
    set(_coslam_sim_ok OFF)
  endif()
endforeach()
if(NOT _coslam_sim_ok)
  message(STATUS "coslam: simulation folders not in the build; encircle::coslam_eval skipped")
  return()
endif()
encircle_add_library(NAME coslam_eval
  SOURCES src/evaluation.cpp
  PUBLIC_DEPS encircle::coslam_core
  PRIVATE_DEPS encircle::sim_camera_core encircle::world_sim_core encircle::sim_common opencv_core)
encircle_add_component(NAME coslam SOURCES src/coslam_component.cpp DEPS encircle::coslam_core encircle::sim_common opencv_imgcodecs)
