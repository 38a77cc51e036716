# ms per 640×480 frame of the tracker at 1000 tracks vs bare calcOpticalFlowPyrLK, plus the
# accuracy and re-check sweeps the defaults were chosen by. Run: bench_feature_tracker all
add_executable(bench_feature_tracker bench_feature_tracker.cpp)
target_link_libraries(bench_feature_tracker PRIVATE encircle::feature_tracker_eval opencv_imgproc opencv_video
  opencv_videoio)
encircle_set_warnings(bench_feature_tracker)
# Robot-side front-end cost on one core per camera (issue 16): decode, track, pack a TrackSet,
# AR tags, pinned to one CPU, on rendered frames of the paper's scene. Run: bench_robot_frontend
if(TARGET encircle::coslam_eval)
  add_executable(bench_robot_frontend bench_robot_frontend.cpp)
  target_link_libraries(bench_robot_frontend PRIVATE encircle::coslam_eval encircle::feature_tracker_msg
    encircle::marker_detector encircle::image_decode opencv_core opencv_imgcodecs)
  encircle_set_warnings(bench_robot_frontend)
endif()
