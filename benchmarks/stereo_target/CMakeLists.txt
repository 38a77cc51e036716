# stereo_target: detection + triangulation per rectified pair at 640×480 (goal ≤ 5 ms on one core),
# Run: bench_stereo_target. And the detection noise per kind vs distance on rendered pairs, which
# gives the component's ball_/marker_detection_* defaults. Run: stereo_detection_noise.
find_package(benchmark REQUIRED)
add_executable(bench_stereo_target bench_stereo_target.cpp)
target_link_libraries(bench_stereo_target PRIVATE encircle::stereo_target_core encircle::camera_core encircle::sim_camera_core encircle::test_common
  opencv_imgproc opencv_imgcodecs opencv_aruco benchmark::benchmark)
encircle_set_warnings(bench_stereo_target)

add_executable(stereo_detection_noise stereo_detection_noise.cpp)
target_link_libraries(stereo_detection_noise PRIVATE encircle::stereo_target_core encircle::test_common
  opencv_imgproc opencv_imgcodecs opencv_aruco)
encircle_set_warnings(stereo_detection_noise)
