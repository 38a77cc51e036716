encircle_add_test(NAME test_feature_tracker
  SOURCES
    test_options.cpp
    test_brief.cpp
    test_detection.cpp
    test_tracker.cpp
    test_evaluation.cpp
    test_occlusion.cpp
    test_offline.cpp
  DEPS encircle::feature_tracker_eval encircle::test_common opencv_imgproc opencv_imgcodecs opencv_video)
encircle_add_test(NAME test_feature_tracker_component SOURCES test_component.cpp
  DEPS encircle::feature_tracker_component encircle::feature_tracker_msg encircle::test_harness opencv_imgproc
    opencv_imgcodecs opencv_aruco)
# The packed track set of distributed CoSLAM (issue 16): tracker descriptors and the codec.
encircle_add_test(NAME test_feature_tracker_track_set SOURCES test_track_set.cpp
  DEPS encircle::feature_tracker_msg encircle::feature_tracker_eval encircle::test_common)
# The AR-tag detector's own library (robot-side, no back-end).
encircle_add_test(NAME test_marker_detector SOURCES test_markers.cpp
  DEPS encircle::marker_detector encircle::test_common opencv_imgproc opencv_aruco)
