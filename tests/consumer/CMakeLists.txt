# find_package(encircle) from an installed tree: a tiny consumer project configures, builds, runs.
add_test(NAME FindPackage.ConsumerProjectBuildsAndRuns
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(FindPackage.ConsumerProjectBuildsAndRuns PROPERTIES TIMEOUT 600 LABELS "install")
