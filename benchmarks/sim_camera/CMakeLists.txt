# The simulated camera's cost per 640x480 frame against 22 ms of one core. Google Benchmark.
# Run: bench_sim_camera [--benchmark_repetitions=5] [--frames N] [--threads T] [--dump DIR]
find_package(benchmark REQUIRED)
add_executable(bench_sim_camera bench_sim_camera.cpp)
target_link_libraries(bench_sim_camera PRIVATE encircle::sim_camera_core opencv_imgcodecs
                                               opencv_features2d benchmark::benchmark)
encircle_set_warnings(bench_sim_camera)
