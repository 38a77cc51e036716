# The scripted evaluation sequence (summary and per-frame CSV) and the per-stage benchmark.
if(NOT TARGET encircle::coslam_eval)
  return()
endif()
add_executable(coslam_sequence run_sequence.cpp)
target_link_libraries(coslam_sequence PRIVATE encircle::coslam_eval)
encircle_set_warnings(coslam_sequence)

add_executable(bench_coslam bench_coslam.cpp)
target_link_libraries(bench_coslam PRIVATE encircle::coslam_eval opencv_core)
encircle_set_warnings(bench_coslam)
