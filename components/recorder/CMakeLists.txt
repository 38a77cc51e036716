# encircle::recorder — `encircle record` / `encircle play` as a library: record DDS topics of any
# project type into an MCAP bag (types and writer QoS discovered on the bus, samples stored as
# received) and replay a bag with its original timing, scaled, or as fast as the readers take it.
# See docs/bag-format.md, "Recording and replay".
encircle_add_library(NAME recorder EXPORTED
  SOURCES
    src/qos_metadata.cpp
    src/recorder.cpp
    src/player.cpp
    src/bag_info.cpp
  PUBLIC_DEPS encircle::dds encircle::bag encircle::introspection
  PRIVATE_DEPS fmt::fmt)
