encircle_add_test(NAME test_coslam
  SOURCES
    test_geometry.cpp
    test_bundle_adjustment.cpp
    test_map.cpp
    test_initializer.cpp
    test_scale.cpp
    test_moving_region.cpp
    test_tracking.cpp
    test_classification.cpp
    test_local_mapping.cpp
    test_unify.cpp
  DEPS encircle::coslam_core Ceres::ceres opencv_core opencv_aruco)
# The BA Jacobian tests check the private cost function directly; the tracking, classification
# and local-mapping tests the private modules of the pipeline.
if(TARGET test_coslam)
  target_include_directories(test_coslam PRIVATE ${PROJECT_SOURCE_DIR}/components/coslam/src)
endif()

# The component on topics (bad input paths).
if(TARGET encircle_coslam_component)
  encircle_add_test(NAME test_coslam_component SOURCES test_coslam_component.cpp
    DEPS encircle::coslam_component encircle::feature_tracker_msg encircle::test_harness opencv_core
    opencv_imgcodecs)
endif()

# The pipeline on rendered frames and the evaluation against ground truth (simulation in the loop).
if(NOT TARGET encircle::coslam_eval)
  return()
endif()
encircle_add_test(NAME test_coslam_sim
  SOURCES
    test_pipeline.cpp
    test_evaluation.cpp
  DEPS encircle::coslam_eval encircle::sim_camera_core encircle::world_sim_core
    encircle::feature_tracker_msg encircle::test_common opencv_core
  TIMEOUT 600)
