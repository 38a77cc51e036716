encircle_add_test(NAME test_world_sim
  SOURCES
    test_unicycle.cpp
    test_target_path.cpp
    test_world.cpp
    test_reference_source.cpp
    test_pan_and_holonomic.cpp
  DEPS encircle::world_sim_core)

# The binding on topics, through the harness: command freshness on the receive clock (a writer's
# clock offset neither extends nor denies a command's life); the world and the reference outputs
# exactly; saturation; NaN and stale commands stop the robot, counted.
encircle_add_test(NAME test_world_sim_component SOURCES test_world_sim_command_clock.cpp test_world_sim_component.cpp
  DEPS encircle::world_sim_component encircle::test_harness)
