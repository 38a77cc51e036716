# Cost of one OrbitController::step with 0, 2 and 8 neighbours (the controller runs at 20 Hz on the
# robot's computer: the budget is 50 ms). Run: bench_orbit_controller
find_package(benchmark REQUIRED)
add_executable(bench_orbit_controller bench_orbit_controller.cpp)
target_link_libraries(bench_orbit_controller PRIVATE encircle::orbit_controller_core benchmark::benchmark)
encircle_set_warnings(bench_orbit_controller)
