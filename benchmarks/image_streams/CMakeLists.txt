# Three robots' 30 Hz image streams through DDS on loopback (issue "Imaging pipeline" benchmarks).
add_executable(bench_image_streams bench_image_streams.cpp)
target_link_libraries(bench_image_streams PRIVATE encircle::dds)
target_compile_definitions(bench_image_streams PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_image_streams)
