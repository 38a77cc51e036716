# stereo_camera: the core (two image folders paired, rectified with a known calibration,
# tolerance, lost side, bad input) and the component end to end with stereo_target on topics.
encircle_add_test(NAME test_stereo_camera
  SOURCES test_stereo_camera.cpp
  DEPS encircle::stereo_camera_core encircle::test_common opencv_imgproc opencv_imgcodecs
       opencv_calib3d opencv_aruco)
encircle_add_test(NAME test_stereo_camera_component DDS
  SOURCES test_stereo_camera_component.cpp
  DEPS encircle::stereo_camera_component encircle::stereo_target_component encircle::test_harness
       opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco)
