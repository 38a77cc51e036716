# The IDL contract: every topic type, compiled by Cyclone's idlc at build time. Any idlc
# diagnostic fails the build (cmake/idlc_strict.cmake); in particular a type without an explicit
# @final triggers idlc's implicit-extensibility warning. Types are @final: plain CDR (XCDR1),
# which ROS 2 and Fast DDS 2.x decode (docs/topics.md).
set(ENCIRCLE_IDL_FILES
  builtin_interfaces.idl std_msgs.idl geometry_msgs.idl sensor_msgs.idl rosgraph_msgs.idl
  nav_msgs.idl encircle.idl)
find_program(ENCIRCLE_IDLC idlc REQUIRED)
set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen/encircle/idl")
file(MAKE_DIRECTORY "${gen_dir}")
set(sources "")
set(headers "")
foreach(idl ${ENCIRCLE_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  set(outs "${gen_dir}/${stem}.c" "${gen_dir}/${stem}.h")
  add_custom_command(OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -DIDLC=${ENCIRCLE_IDLC} -DOUT=${gen_dir}
            -DINC=${CMAKE_CURRENT_SOURCE_DIR} -DFILE=${CMAKE_CURRENT_SOURCE_DIR}/${idl}
            -P ${PROJECT_SOURCE_DIR}/cmake/idlc_strict.cmake
    DEPENDS ${ENCIRCLE_IDL_FILES} ${PROJECT_SOURCE_DIR}/cmake/idlc_strict.cmake
    COMMENT "idlc ${idl}")
  list(APPEND sources "${gen_dir}/${stem}.c")
  list(APPEND headers "${gen_dir}/${stem}.h")
endforeach()
add_library(encircle_msgs STATIC ${sources} ${headers})
add_library(encircle::msgs ALIAS encircle_msgs)
encircle_set_layer(encircle_msgs robot)  # the topic contract: shared by every layer
set_target_properties(encircle_msgs PROPERTIES EXPORT_NAME msgs POSITION_INDEPENDENT_CODE ON)
target_include_directories(encircle_msgs PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(encircle_msgs PUBLIC CycloneDDS::ddsc)
install(TARGETS encircle_msgs EXPORT encircleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/encircle/idl)
