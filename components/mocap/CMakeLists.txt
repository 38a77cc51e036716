# mocap — OptiTrack NatNet motion capture (seed 001 §4). mocap_core: the NatNet 3.x/4.x wire format,
# the UDP client, the up-axis / offset / clock conversions — plain C++, no DDS. The component binds
# it to one PoseStamped topic per rigid body.
encircle_add_library(NAME mocap_core
  SOURCES
    src/natnet.cpp
    src/mocap_frames.cpp
    src/udp_socket.cpp
    src/natnet_client.cpp
  PUBLIC_DEPS encircle::core Eigen3::Eigen
  PRIVATE_DEPS encircle::geometry)

encircle_add_component(NAME mocap SOURCES src/mocap_component.cpp DEPS encircle::mocap_core)
