# evaluation -> simulation -> robot is allowed (unless the simulation links back: "sim_on_eval").
if(PROBE_CASE STREQUAL "sim_on_eval")
  encircle_add_library(NAME eval_lib SOURCES ../../components/probe.cpp)
else()
  encircle_add_library(NAME eval_lib SOURCES ../../components/probe.cpp PUBLIC_DEPS encircle::sim_lib)
endif()
