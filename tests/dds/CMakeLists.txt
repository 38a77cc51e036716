encircle_add_test(NAME test_dds_qos SOURCES test_qos.cpp DEPS encircle::dds encircle::test_support)
encircle_add_test(NAME test_dds_pubsub SOURCES test_pubsub.cpp DEPS encircle::dds encircle::test_support)
add_executable(dds_test_peer dds_test_peer.cpp)
target_link_libraries(dds_test_peer PRIVATE encircle::dds)
encircle_set_warnings(dds_test_peer)
target_compile_definitions(test_dds_pubsub PRIVATE DDS_TEST_PEER="$<TARGET_FILE:dds_test_peer>")
add_dependencies(test_dds_pubsub dds_test_peer)
encircle_add_test(NAME test_dds_every_type
  SOURCES test_every_type.cpp ${PROJECT_SOURCE_DIR}/tests/introspection/c_sample.cpp
  DEPS encircle::dds encircle::introspection encircle::test_support)
target_include_directories(test_dds_every_type PRIVATE ${PROJECT_SOURCE_DIR}/tests/introspection)
target_compile_definitions(test_dds_every_type PRIVATE DDS_TEST_PEER="$<TARGET_FILE:dds_test_peer>")
add_dependencies(test_dds_every_type dds_test_peer)
