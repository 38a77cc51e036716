# DDS layer benchmarks (loopback only, two processes each):
#   bench_dds       round trip and throughput of the typed layer vs Cyclone's ddsperf, and secured
#                   (DDS Security) vs plain (< 3 min)
#   bench_dds_loss  the lossy-link experiment: the QoS profiles' streams under 0/5/10/20 % loss
# Run both: benchmarks/dds/run [build-dir]
add_executable(bench_dds bench_dds.cpp)
target_link_libraries(bench_dds PRIVATE encircle::dds encircle::security)
target_compile_definitions(bench_dds PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_dds)

add_executable(bench_dds_loss bench_dds_loss.cpp)
target_link_libraries(bench_dds_loss PRIVATE encircle::dds)
target_compile_definitions(bench_dds_loss PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_dds_loss)
