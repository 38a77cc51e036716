encircle_add_test(NAME test_orbit_controller
  SOURCES test_pid.cpp test_orbit_law.cpp test_keep_off.cpp test_orbit_controller.cpp
  DEPS encircle::orbit_controller_core)

# Closed-loop kinematic simulation of the default gains (unicycles at 100 Hz, controllers at 20 Hz),
# optionally with the target estimator in the loop.
encircle_add_test(NAME test_orbit_closed_loop
  SOURCES test_orbit_closed_loop.cpp
  DEPS encircle::orbit_controller_core encircle::target_estimator_core)

# The binding on topics, through the harness: hand-worked commands, bad input counted, zero on stop.
encircle_add_test(NAME test_orbit_controller_component SOURCES test_orbit_controller_component.cpp
  DEPS encircle::orbit_controller_component encircle::test_harness)
