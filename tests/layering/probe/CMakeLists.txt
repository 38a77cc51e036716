# A project laid out like encircle (components/, simulation/, evaluation/) to exercise the
# layering check; PROBE_CASE picks the link graph (tests/layering/run_probe.cmake).
cmake_minimum_required(VERSION 3.25)
project(encircle_layering_probe LANGUAGES CXX)
include(${ENCIRCLE_HELPERS})
add_subdirectory(components/robot_mid)
add_subdirectory(components/robot_lib)
add_subdirectory(simulation/sim_lib)
add_subdirectory(evaluation/eval_lib)
encircle_check_layering()
