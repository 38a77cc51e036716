encircle_add_test(NAME test_sync
  SOURCES
    test_policy_scenarios.cpp
    test_silence.cpp
    test_robustness.cpp
    test_properties.cpp
  DEPS encircle::sync_core encircle::test_common)
encircle_add_test(NAME test_sync_component SOURCES test_sync_component.cpp
  DEPS encircle::sync_component encircle::feature_tracker_msg encircle::test_harness)
