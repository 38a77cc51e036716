# Helpers shared by the test suites (DDS isolation: a domain per test).
add_library(encircle_test_support INTERFACE)
add_library(encircle::test_support ALIAS encircle_test_support)
target_include_directories(encircle_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(encircle_test_support INTERFACE encircle::dds GTest::gtest)
# running_host.hpp needs the runtime: tests that include it link encircle::runtime themselves.
