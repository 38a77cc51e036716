# encircle::metrics_core — what a run is judged by (seed 000 §IV-C, Figs. 6–9, design.md "Metrics
# the simulation reports"): per-instant yaw / ratio / neighbour errors from ground truth and from the
# system's own estimates, the metrics.csv time series, summary.json, the paper's success criteria
# and a self-contained HTML report (inline SVG). Three units: the computation (instant, table,
# summary, slam, criteria, recorder), the file formats (files.hpp: metrics.csv, summary.json) and
# the report (report.hpp, svg.hpp). Plain C++: no DDS.
encircle_add_library(NAME metrics_core
  SOURCES
    # computation
    src/instant.cpp
    src/table.cpp
    src/summary.cpp
    src/slam.cpp
    src/criteria.cpp
    src/recorder.cpp
    # file formats: metrics.csv, summary.json (files.hpp)
    src/csv_file.cpp
    src/summary_file.cpp
    # report: report.html with inline SVG plots
    src/svg.cpp
    src/report.cpp
  PUBLIC_DEPS encircle::core encircle::io encircle::geometry Eigen3::Eigen)
# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME metrics SOURCES src/metrics_component.cpp DEPS encircle::metrics_core)
