encircle_add_test(NAME test_introspection
  SOURCES
    c_sample.cpp
    test_idl_parser.cpp
    test_cdr_cyclone.cpp
    test_cdr_hand.cpp
  DEPS encircle::introspection encircle::msgs yaml-cpp)
