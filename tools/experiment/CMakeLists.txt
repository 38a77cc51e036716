# encircle::experiment — QoS experiments (docs/network.md, "QoS experiments"): the sweep spec
# (loss levels, bursts, bandwidth caps, QoS profile variants, seeds) with file:line diagnostics,
# each point as a run folder with its derived manifest, profiles and faults files, and the
# results of the runs (summary.json's criteria, ports/<host>.json's delivery, launch.json's
# packets) as results.csv and index.html. Used by `encircle experiment`.
encircle_add_library(NAME experiment
  SOURCES src/spec.cpp src/run.cpp src/results.cpp
  PUBLIC_DEPS encircle::testbed encircle::runtime
  PRIVATE_DEPS encircle::metrics_core encircle::io yaml-cpp nlohmann_json::nlohmann_json)
