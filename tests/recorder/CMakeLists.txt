encircle_add_test(NAME test_recorder DDS
  SOURCES
    recorder_test_util.cpp
    test_qos_metadata.cpp
    test_bag_info.cpp
    test_player.cpp
    test_record_play.cpp
  DEPS encircle::recorder encircle::test_support)
