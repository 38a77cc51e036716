# Cost of the target estimate per batch: geometric median (Weiszfeld / Vardi–Zhang) against the
# SFU code's medoid (the baseline, O(n²)), and a whole TargetEstimator::update. Run: bench_target_estimator
find_package(benchmark REQUIRED)
add_executable(bench_target_estimator bench_target_estimator.cpp)
target_link_libraries(bench_target_estimator PRIVATE encircle::target_estimator_core benchmark::benchmark)
encircle_set_warnings(bench_target_estimator)
