# Synchronizer overhead per published set and per message: 3 and 8 cameras at 30 Hz with capture
# jitter and delivery delay, against bare per-stream queueing (BM_Fifo_Baseline) and the 33 ms
# frame budget (counter frame_period_share). Google Benchmark. Run: bench_sync
find_package(benchmark REQUIRED)
add_executable(bench_sync bench_sync.cpp)
target_link_libraries(bench_sync PRIVATE encircle::sync_core benchmark::benchmark)
encircle_set_warnings(bench_sync)
