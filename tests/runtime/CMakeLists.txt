encircle_add_test(NAME test_runtime SOURCES test_params.cpp test_manifest.cpp test_overrides.cpp test_container.cpp
  test_lockstep.cpp
  DEPS encircle::runtime encircle::test_harness)
