# orbit_controller: seed 000 §III-B — eqs. 1-4, PID on yaw, FOV clamp, Table I neighbour rules,
# last-known-position recovery. The core knows no DDS.
encircle_add_library(NAME orbit_controller_core
  SOURCES src/pid.cpp src/orbit_law.cpp src/keep_off.cpp src/orbit_controller.cpp
  PUBLIC_DEPS encircle::core encircle::geometry Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME orbit_controller SOURCES src/orbit_controller_component.cpp DEPS encircle::orbit_controller_core)
