encircle_add_test(NAME test_pan_servo
  SOURCES test_maestro.cpp
  DEPS encircle::pan_servo_core)

# The fake Maestro on a pseudo-terminal, spoken to byte by byte.
encircle_add_test(NAME test_fake_maestro SOURCES test_fake_maestro.cpp
  DEPS encircle::pan_servo_fake encircle::test_harness)

# The component on topics against the fake Maestro.
encircle_add_test(NAME test_pan_servo_component SOURCES test_pan_servo_component.cpp
  DEPS encircle::pan_servo_component encircle::pan_servo_fake encircle::test_harness)
