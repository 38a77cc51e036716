# Camera core (no DDS) and the camera component in a Container (DDS, loopback, own domain).
encircle_add_test(NAME test_camera
  SOURCES test_sources.cpp test_camera.cpp test_camera_device.cpp
  DEPS encircle::camera_core encircle::test_common opencv_imgcodecs opencv_videoio)
encircle_add_test(NAME test_camera_component DDS
  SOURCES test_camera_component.cpp
  DEPS encircle::camera_component encircle::test_harness opencv_imgcodecs opencv_videoio)
