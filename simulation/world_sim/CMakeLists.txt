# world_sim — the simulated world of seed 000 §IV: unicycle robots with iRobot Create 1 limits, the
# moving target, the room, ground truth, and a CoSLAM stand-in (noisy poses, dynamic points).
# The core knows nothing of DDS.
encircle_add_library(NAME world_sim_core
  SOURCES
    src/unicycle.cpp
    src/target_path.cpp
    src/world.cpp
    src/reference_source.cpp
    src/pan_joint.cpp
    src/holonomic_body.cpp
  PUBLIC_DEPS encircle::core encircle::geometry Eigen3::Eigen)

# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME world_sim SOURCES src/world_sim_component.cpp DEPS encircle::world_sim_core)
