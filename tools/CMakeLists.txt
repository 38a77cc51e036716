# The `encircle` executable: every component linked in, one CLI.
# The netns testbed library (launch --netns, tests/netns) first.
add_subdirectory(testbed)
# The QoS experiment sweep (encircle experiment), when the metrics it judges runs by is built.
if(TARGET encircle::metrics_core)
  add_subdirectory(experiment)
endif()
encircle_generate_component_registry(ENCIRCLE_REGISTRY_SRC)
add_library(encircle_components STATIC ${ENCIRCLE_REGISTRY_SRC})
add_library(encircle::components ALIAS encircle_components)
target_link_libraries(encircle_components PUBLIC encircle::runtime ${ENCIRCLE_COMPONENT_LIBS})
encircle_set_warnings(encircle_components)

# Framework commands, then the commands of the libraries present in this build (all of them in a
# normal build; ENCIRCLE_ONLY_DIRS builds may leave some out).
set(cli_dir ${CMAKE_CURRENT_SOURCE_DIR}/encircle)
set(cli_sources ${cli_dir}/main.cpp ${cli_dir}/cmd_launch.cpp ${cli_dir}/cmd_validate.cpp
  ${cli_dir}/cmd_components.cpp ${cli_dir}/cmd_topics.cpp ${cli_dir}/cmd_status.cpp ${cli_dir}/cmd_echo.cpp
  ${cli_dir}/cmd_security.cpp)
set(cli_libs encircle::components encircle::testbed encircle::security CLI11::CLI11 yaml-cpp nlohmann_json::nlohmann_json)
# command file -> library it needs
set(optional_commands
  "cmd_report.cpp=metrics_core"
  "cmd_bag.cpp=recorder"  # encircle::recorder links encircle::bag
  "cmd_track.cpp=feature_tracker_eval"
  "cmd_slam.cpp=slam_offline"
  "cmd_fake.cpp=create_base_fake"
  "cmd_pub.cpp=introspection"
  "cmd_fake_natnet.cpp=natnet_fake"
  "cmd_fake_maestro.cpp=pan_servo_fake"
  "cmd_calibrate.cpp=calibration"
  "cmd_experiment.cpp=experiment")
foreach(entry ${optional_commands})
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 file)
  list(GET pair 1 lib)
  if(EXISTS ${cli_dir}/${file} AND TARGET encircle::${lib})
    list(APPEND cli_sources ${cli_dir}/${file})
    list(APPEND cli_libs encircle::${lib})
  endif()
endforeach()
add_executable(encircle ${cli_sources})
target_link_libraries(encircle PRIVATE ${cli_libs})
if(TARGET encircle::introspection)
  target_link_libraries(encircle PRIVATE encircle::introspection)
  target_compile_definitions(encircle PRIVATE ENCIRCLE_HAVE_INTROSPECTION=1)
endif()
encircle_set_warnings(encircle)
install(TARGETS encircle RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
