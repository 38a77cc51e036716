# JPEG encode/decode cost per 640x480 frame and the stream's bandwidth at 30 Hz. Google Benchmark.
# Run: bench_camera [--benchmark_repetitions=5]
find_package(benchmark REQUIRED)
add_executable(bench_camera bench_camera.cpp)
target_link_libraries(bench_camera PRIVATE encircle::camera_core opencv_imgcodecs opencv_imgproc
                                           opencv_videoio benchmark::benchmark)
encircle_set_warnings(bench_camera)
