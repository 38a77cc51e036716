encircle_add_test(NAME test_goto_controller SOURCES test_goto_controller.cpp
  DEPS encircle::goto_controller_core encircle::test_common)

# The binding on topics, through the harness: hand-worked command, bad input counted, zero on stop.
encircle_add_test(NAME test_goto_controller_component SOURCES test_goto_controller_component.cpp
  DEPS encircle::goto_controller_component encircle::test_harness)
