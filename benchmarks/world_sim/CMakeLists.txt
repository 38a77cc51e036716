# How long a seed 000 run (133.4 s of simulation, 3 robots, 10 ms step) takes on this machine.
add_executable(bench_world_sim bench_world_sim.cpp)
target_link_libraries(bench_world_sim PRIVATE encircle::world_sim_core)
encircle_set_warnings(bench_world_sim)
