# The lossy-link emulation and the WiFi Cyclone config, checked on loopback:
#   test_qos_loss   XmitLossiness drops a plausible fraction of a best-effort stream (seen in the
#                   header seq), reliable delivers everything in order; qos/cyclonedds-wifi.xml is
#                   valid for Cyclone 0.10.2 (loaded with its interface and peers moved to loopback)
#   qos_loss_peer   the lossy writer process of the first test
add_executable(qos_loss_peer qos_loss_peer.cpp)
target_link_libraries(qos_loss_peer PRIVATE encircle::dds)
encircle_set_warnings(qos_loss_peer)
encircle_add_test(NAME test_qos_loss SOURCES test_qos_loss.cpp DEPS encircle::dds encircle::test_support)
target_compile_definitions(test_qos_loss PRIVATE QOS_LOSS_PEER="$<TARGET_FILE:qos_loss_peer>")
add_dependencies(test_qos_loss qos_loss_peer)
