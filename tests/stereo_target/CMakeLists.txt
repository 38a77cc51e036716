# The stereo_target core: detection on rendered pairs against truth, pose lookup, triangulation of
# a pair's observations; the component on topics.
encircle_add_test(NAME test_stereo_target
  SOURCES test_detector.cpp test_pose_history.cpp test_pair_targets.cpp
  DEPS encircle::stereo_target_core encircle::test_common opencv_imgproc opencv_imgcodecs opencv_aruco)

encircle_add_test(NAME test_stereo_target_component SOURCES test_stereo_target_component.cpp
  DEPS encircle::stereo_target_component encircle::camera_core encircle::test_harness
  opencv_imgproc opencv_imgcodecs opencv_aruco)
