# The CMake layering check (cmake/EncircleHelpers.cmake, encircle_check_layering): a tiny project
# laid out like this one is configured with a clean link graph (must configure) and with each
# kind of violation (must fail, naming both libraries and the chain of links).
if(NOT ENCIRCLE_BUILD_TESTS)
  return()
endif()
add_test(NAME layering_check_fires_on_violations
  COMMAND ${CMAKE_COMMAND}
    -DPROBE_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/probe
    -DPROBE_BINARY_DIR=${CMAKE_CURRENT_BINARY_DIR}/probe
    -DENCIRCLE_HELPERS=${PROJECT_SOURCE_DIR}/cmake/EncircleHelpers.cmake
    -DPROBE_GENERATOR=${CMAKE_GENERATOR}
    -DPROBE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_probe.cmake)
set_tests_properties(layering_check_fires_on_violations PROPERTIES TIMEOUT 300 LABELS cmake)
