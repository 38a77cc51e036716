encircle_add_test(NAME test_world_sim
  SOURCES
    test_unicycle.cpp
    test_target_path.cpp
    test_world.cpp
    test_reference_source.cpp
  DEPS encircle::world_sim_core)
