encircle_add_test(NAME test_metrics
  SOURCES
    test_instant.cpp
    test_table.cpp
    test_summary.cpp
    test_criteria.cpp
    test_svg.cpp
    test_report.cpp
    test_slam.cpp
    test_dropout.cpp
  DEPS encircle::metrics_core encircle::orbit_controller_core encircle::test_common)
# Renders a generated report with headless chromium (skipped when chromium is not installed).
encircle_add_test(NAME test_metrics_render
  SOURCES test_render.cpp
  DEPS encircle::metrics_core opencv_core opencv_imgcodecs
  LABELS render)
if(TARGET test_metrics_render)
  target_compile_definitions(test_metrics_render PRIVATE
    ENCIRCLE_CHECK_REPORT="${CMAKE_CURRENT_SOURCE_DIR}/../../scripts/check-report")
endif()
# The binding on topics, through the harness: a hand-worked formation, malformed input counted.
encircle_add_test(NAME test_metrics_component SOURCES test_metrics_component.cpp
  DEPS encircle::metrics_component encircle::test_harness)
# scripts/slam-drift (the per-window frame drift of a SLAM run) on made-up runs and bad input.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME SlamDrift.RecoversAKnownRotationPerWindowAndRefusesBadInput
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_slam_drift.py
            ${PROJECT_SOURCE_DIR}/scripts/slam-drift)
endif()
