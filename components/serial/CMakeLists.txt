# encircle::serial — the robot side's serial layer (no DDS): termios ports opened raw 8N1 without
# flow control at a given baud, reads and writes with timeouts, errors naming the device; and the
# pseudo-terminal pairs the device fakes (create_base, pan_servo) speak on.
encircle_add_library(NAME serial
  SOURCES src/serial_port.cpp src/pty.cpp src/fake_device.cpp
  PUBLIC_DEPS encircle::core)
