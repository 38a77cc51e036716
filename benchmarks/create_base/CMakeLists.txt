# create_base command-to-serial latency: a cmd_vel sample written on DDS (loopback) until its
# Drive Direct bytes arrive at the fake robot's end of the pseudo-terminal. Takes its DDS domain
# from the tests' leases (tests/support), so it is built with the tests.
if(NOT ENCIRCLE_BUILD_TESTS)
  return()
endif()
add_executable(bench_create_base bench_create_base.cpp)
target_link_libraries(bench_create_base PRIVATE encircle::create_base_component encircle::create_base_fake
  encircle::runtime encircle::test_support encircle::bench_common)
target_compile_definitions(bench_create_base PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_create_base)
