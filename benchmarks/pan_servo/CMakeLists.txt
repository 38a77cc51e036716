# pan_servo command-to-serial latency: a PanCommand written on DDS (loopback) until its Set Target
# bytes arrive at the fake Maestro's end of the pseudo-terminal. DDS domain from the tests' leases.
if(NOT ENCIRCLE_BUILD_TESTS)
  return()
endif()
add_executable(bench_pan_servo bench_pan_servo.cpp)
target_link_libraries(bench_pan_servo PRIVATE encircle::pan_servo_component encircle::pan_servo_fake
  encircle::runtime encircle::test_support encircle::bench_common)
target_compile_definitions(bench_pan_servo PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
encircle_set_warnings(bench_pan_servo)
