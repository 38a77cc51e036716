# The CoSLAM front-end tracker on rendered simulation frames (benchmarks/tracker_eval's library):
# ground truth of rendered frames, the false-track check against the re-check, sample sizes.
if(NOT TARGET encircle::tracker_eval)
  message(STATUS "tests/tracker_eval: skipped, encircle::tracker_eval is built by "
                 "benchmarks/tracker_eval (ENCIRCLE_BUILD_BENCHMARKS is OFF or the folder is filtered out)")
  return()
endif()
encircle_add_test(NAME test_tracker_eval
  SOURCES
    test_rendered_truth.cpp
    test_bandwidth.cpp
    test_scenarios.cpp
  DEPS encircle::tracker_eval
  TIMEOUT 120)
