# Cost of one NBV iteration with 1 and 3 targets: fusing a view into each target's filter and one
# next_best_view step (gradient of the fused trace, projection, backtracking) on the stereo model.
# Issue 11's budget: 1 ms for 3 targets on one core. Run: bench_nbv
find_package(benchmark REQUIRED)
add_executable(bench_nbv bench_nbv.cpp)
target_link_libraries(bench_nbv PRIVATE encircle::nbv_core benchmark::benchmark)
encircle_set_warnings(bench_nbv)
