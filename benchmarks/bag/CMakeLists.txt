# Recording throughput (MB/s written and read, uncompressed and zstd) and CDR introspection cost
# per sample, against the load the imaging pipeline puts on the recorder. Google Benchmark.
# Run: bench_bag [--benchmark_repetitions=5] [dir]
find_package(benchmark REQUIRED)
add_executable(bench_bag bench_bag.cpp)
target_link_libraries(bench_bag PRIVATE encircle::bag encircle::introspection benchmark::benchmark)
target_compile_definitions(bench_bag PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_bag)
