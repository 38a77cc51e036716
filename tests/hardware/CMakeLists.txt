# The hardware adapters through the `encircle` executable, as a person brings them up: a device
# fake in one process, the adapter launched from a manifest with per-site --set overrides, and
# `encircle pub` commanding by hand.
encircle_add_test(NAME test_hardware_cli SOURCES test_hardware_cli.cpp DEPS encircle::test_support)
if(TARGET test_hardware_cli)
  target_compile_definitions(test_hardware_cli PRIVATE ENCIRCLE_EXE="$<TARGET_FILE:encircle>")
  add_dependencies(test_hardware_cli encircle)
endif()
if(TARGET encircle::create_base_fake AND TARGET encircle::components)
  encircle_add_test(NAME test_robot_hosts SOURCES test_robot_hosts.cpp
    DEPS encircle::components encircle::create_base_fake encircle::test_harness)
endif()
if(TARGET encircle::create_base_fake AND TARGET encircle::pan_servo_fake AND TARGET encircle::natnet_fake
   AND TARGET encircle::calibration AND TARGET encircle::components)
  encircle_add_test(NAME test_stereo_rig_host SOURCES test_stereo_rig_host.cpp
    DEPS encircle::components encircle::calibration encircle::create_base_fake
         encircle::pan_servo_fake encircle::natnet_fake encircle::test_harness)
endif()
