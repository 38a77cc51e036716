# The scripted evaluation sequence (summary and per-frame CSV) and the per-stage benchmark.
add_executable(coslam_sequence run_sequence.cpp)
target_link_libraries(coslam_sequence PRIVATE encircle::coslam_eval)
encircle_set_warnings(coslam_sequence)
