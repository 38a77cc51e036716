# The shared vocabulary and the one camera model (no DDS), and its CameraInfo conversion.
encircle_add_test(NAME test_geometry
  SOURCES test_vocabulary.cpp test_camera_model.cpp test_camera_info_yaml.cpp test_stereo_pair.cpp
  DEPS encircle::geometry encircle::test_common opencv_core opencv_calib3d)
encircle_add_test(NAME test_camera_info_msg
  SOURCES test_camera_info_msg.cpp
  DEPS encircle::dds_geometry encircle::test_common)
