# encircle::testbed — the multi-host testbed on one machine (docs/network.md): a Linux network
# namespace per host of a manifest, veth pairs to a bridge in a namespace of its own, addresses in
# 198.18.0.0/24 only, and per-link faults (random loss, bursts, bandwidth cap, link cuts) by
# nftables inside the namespaces. Used by `encircle launch --all --netns` and tests/netns.
encircle_add_library(NAME testbed
  SOURCES src/command.cpp src/faults.cpp src/testbed.cpp src/fault_runner.cpp
    src/yaml_diagnostics.cpp
  PUBLIC_DEPS encircle::runtime Threads::Threads
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
