find_package(ZLIB REQUIRED)  # reference CRC-32 for the independent MCAP walker
encircle_add_test(NAME test_bag
  SOURCES
    mcap_walk.cpp
    test_bag.cpp
  DEPS encircle::bag encircle::introspection ZLIB::ZLIB)
