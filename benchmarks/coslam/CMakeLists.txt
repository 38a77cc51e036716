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

# A recorded distributed run through CoSLAM's input paths, open loop: the images tracked at the
# base, the recorded track sets, the robots' trackers offline, fresher descriptors (issue 16).
# Run: bench_trackset_replay REC.mcap (docs/results.md, "Distributed CoSLAM").
add_executable(bench_trackset_replay bench_trackset_replay.cpp)
target_link_libraries(bench_trackset_replay PRIVATE encircle::coslam_core encircle::bag
  encircle::dds_geometry encircle::image_decode encircle::feature_tracker_msg encircle::dds opencv_core)
encircle_set_warnings(bench_trackset_replay)
