encircle_add_test(NAME test_nbv_core SOURCES test_fusion.cpp test_nbv.cpp test_nbv_stereo.cpp test_planner.cpp
  DEPS encircle::nbv_core encircle::test_common)
