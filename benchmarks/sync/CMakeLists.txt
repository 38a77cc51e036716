# Synchronizer overhead per published set and per message: 3 cameras at 30 Hz with capture
# jitter and delivery delay, against bare per-stream queueing and the 33 ms frame budget.
# Run: bench_sync
add_executable(bench_sync bench_sync.cpp)
target_link_libraries(bench_sync PRIVATE encircle::sync_core)
encircle_set_warnings(bench_sync)
