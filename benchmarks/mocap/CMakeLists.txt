# NatNet packet -> published pose latency of the mocap component (loopback UDP, one process):
# the fake server sends frames, a DDS reader takes the poses. Run: bench_mocap [frames] [rate_hz]
# DDS domain from the tests' leases (encircle::test_support).
if(NOT ENCIRCLE_BUILD_TESTS)
  return()
endif()
add_executable(bench_mocap bench_mocap.cpp)
target_link_libraries(bench_mocap PRIVATE encircle::mocap_component encircle::natnet_fake
  encircle::test_support)
target_include_directories(bench_mocap PRIVATE ${PROJECT_SOURCE_DIR}/benchmarks/dds)
target_compile_definitions(bench_mocap PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_mocap)
