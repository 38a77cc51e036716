# pan_servo: the Pololu Maestro adapter for the stereo rig's pan gearbox (seed 001 §12). The core
# (compact protocol with CRC-7, calibration, the poll) knows no DDS and does no I/O; the fake
# Maestro speaks the protocol on a pseudo-terminal for tests and `encircle fake maestro`.
encircle_add_library(NAME pan_servo_core
  SOURCES src/maestro.cpp src/pan_core.cpp
  PUBLIC_DEPS encircle::core)

# The fake controller (a thread on a pseudo-terminal): tests, benchmarks and `encircle fake maestro`.
encircle_add_library(NAME pan_servo_fake
  SOURCES src/fake_maestro.cpp
  PUBLIC_DEPS encircle::pan_servo_core encircle::serial Threads::Threads)

encircle_add_component(NAME pan_servo SOURCES src/pan_servo_component.cpp
  DEPS encircle::pan_servo_core encircle::serial)
