encircle_add_test(NAME test_coslam
  SOURCES
    test_geometry.cpp
    test_bundle_adjustment.cpp
    test_map.cpp
    test_initializer.cpp
  DEPS encircle::coslam_core Ceres::ceres opencv_core opencv_aruco)
# The BA Jacobian tests check the private cost function directly.
if(TARGET test_coslam)
  target_include_directories(test_coslam PRIVATE ${PROJECT_SOURCE_DIR}/components/coslam/src)
endif()
