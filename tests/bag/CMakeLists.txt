find_package(ZLIB REQUIRED)  # reference CRC-32 for the independent MCAP walker
encircle_add_test(NAME test_bag
  SOURCES
    mcap_walk.cpp
    test_bag.cpp
  DEPS encircle::bag encircle::introspection ZLIB::ZLIB)
# A hand-made zstd frame without a content size (what a damaged or hostile file can hold).
find_package(zstd CONFIG QUIET)
if(TARGET zstd::libzstd_shared)
  target_link_libraries(test_bag PRIVATE zstd::libzstd_shared)
  target_compile_definitions(test_bag PRIVATE ENCIRCLE_TEST_HAVE_ZSTD=1)
endif()
