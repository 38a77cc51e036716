encircle_add_test(NAME test_nbv_core SOURCES test_fusion.cpp test_nbv.cpp test_nbv_consider.cpp test_nbv_stereo.cpp test_planner.cpp
  DEPS encircle::nbv_core encircle::test_common)

# The binding on topics, through the harness: the core's goal, the fused topic, bad input counted.
encircle_add_test(NAME test_nbv_planner_component SOURCES test_nbv_planner_component.cpp
  DEPS encircle::nbv_planner_component encircle::dds_geometry encircle::test_harness)
