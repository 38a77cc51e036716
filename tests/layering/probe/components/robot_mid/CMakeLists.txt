# Robot-side, linked by robot_lib; in the "transitive" case it privately links the simulation.
set(deps "")
if(PROBE_CASE STREQUAL "transitive")
  set(deps encircle::sim_lib)
endif()
encircle_add_library(NAME robot_mid SOURCES ../probe.cpp PRIVATE_DEPS ${deps})
