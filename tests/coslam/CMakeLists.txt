encircle_add_test(NAME test_coslam
  SOURCES
    test_geometry.cpp
  DEPS encircle::coslam_core)
