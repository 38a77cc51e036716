# encircle::metrics_core — what a run is judged by (seed 000 §IV-C, Figs. 6–9, design.md "Metrics
# the simulation reports"): per-instant yaw / ratio / neighbour errors from ground truth and from the
# system's own estimates, the metrics.csv time series, summary.json, the paper's success criteria
# and a self-contained HTML report (inline SVG). Plain C++: no DDS.
encircle_add_library(NAME metrics_core
  SOURCES
    src/instant.cpp
    src/table.cpp
    src/recorder.cpp
    src/json.cpp
    src/summary.cpp
    src/slam.cpp
    src/criteria.cpp
    src/svg.cpp
    src/report.cpp
  PUBLIC_DEPS encircle::core encircle::sim_common Eigen3::Eigen)
# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME metrics SOURCES src/metrics_component.cpp DEPS encircle::metrics_core)
