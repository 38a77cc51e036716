# encircle slam on recordings made in the test from the CoSLAM evaluation's rendered sequence.
encircle_add_test(NAME test_slam_offline
  SOURCES test_slam_offline.cpp
  DEPS encircle::slam_offline encircle::coslam_eval encircle::bag encircle::dds_geometry
       encircle::introspection encircle::geometry encircle::io opencv_core opencv_imgcodecs
  TIMEOUT 600)
