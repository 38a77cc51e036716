encircle_add_test(NAME test_sim_camera
  SOURCES
    test_support.cpp
    test_geometry.cpp
    test_texture.cpp
    test_markers.cpp
    test_realism.cpp
    test_ground_truth.cpp
    test_options.cpp
  DEPS encircle::sim_camera_core encircle::test_common opencv_imgproc opencv_imgcodecs opencv_features2d opencv_aruco opencv_calib3d
  LABELS sim)
encircle_add_test(NAME test_sim_camera_component SOURCES test_sim_camera_component.cpp
  DEPS encircle::sim_camera_component encircle::test_harness opencv_imgcodecs opencv_core
  LABELS sim)
# The rendered stereo rig (issue 11): balls as spheres, the pair, stereo_target's detector on it.
encircle_add_test(NAME test_sim_stereo SOURCES test_stereo_rendering.cpp
  DEPS encircle::sim_camera_core encircle::stereo_target_core encircle::test_common opencv_imgcodecs opencv_imgproc
  LABELS sim)
encircle_add_test(NAME test_sim_stereo_camera_component SOURCES test_sim_stereo_camera_component.cpp
  DEPS encircle::sim_stereo_camera_component encircle::test_harness opencv_imgcodecs opencv_imgproc opencv_core
  LABELS sim)
