encircle_add_test(NAME test_nbv_core SOURCES test_fusion.cpp test_nbv.cpp
  DEPS encircle::nbv_core encircle::test_common)
