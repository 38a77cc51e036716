encircle_add_test(NAME test_recorder DDS
  SOURCES
    recorder_test_util.cpp
    test_qos_metadata.cpp
    test_bag_info.cpp
    test_player.cpp
    test_record_play.cpp
  DEPS encircle::recorder encircle::test_support)
add_executable(recorder_test_peer recorder_test_peer.cpp)
target_link_libraries(recorder_test_peer PRIVATE encircle::recorder)
encircle_set_warnings(recorder_test_peer)
target_compile_definitions(test_recorder PRIVATE RECORDER_TEST_PEER="$<TARGET_FILE:recorder_test_peer>")
add_dependencies(test_recorder recorder_test_peer)
