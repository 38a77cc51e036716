set(deps encircle::robot_lib)  # simulation -> robot is allowed
if(PROBE_CASE STREQUAL "sim_on_eval")
  list(APPEND deps encircle::eval_lib)
endif()
encircle_add_library(NAME sim_lib SOURCES ../../components/probe.cpp PUBLIC_DEPS ${deps})
