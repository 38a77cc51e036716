# What the command-to-device benchmarks share (bench_create_base, bench_pan_servo): the machine
# line they print and the write-a-command-and-wait-for-the-fake latency loop. Header only.
add_library(encircle_bench_common INTERFACE)
add_library(encircle::bench_common ALIAS encircle_bench_common)
target_include_directories(encircle_bench_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(encircle_bench_common INTERFACE encircle::core)
