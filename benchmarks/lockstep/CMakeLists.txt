# The lockstep protocol's cost: a lockstep manifest (default: the paper's run,
# deployment/sim-two-robots.yaml) with every host in its own process against the same components in
# one process, side by side; checks both give the same summary.json. Run: bench_lockstep [--rounds N]
# DDS domain from the tests' leases (encircle::test_support).
if(NOT ENCIRCLE_BUILD_TESTS)
  return()
endif()
add_executable(bench_lockstep bench_lockstep.cpp)
target_link_libraries(bench_lockstep PRIVATE encircle::runtime encircle::test_support yaml-cpp
  nlohmann_json::nlohmann_json)
target_compile_definitions(bench_lockstep PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
add_dependencies(bench_lockstep encircle)
encircle_set_warnings(bench_lockstep)
