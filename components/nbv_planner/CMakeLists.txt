# nbv_planner: seed 001 §10-12 — Kalman fusion of stereo triangulations per target, the next best
# view by gradient descent on the fused trace (relative stage, then the world), realised on a
# holonomic body, a Create with a pan servo, or a Create alone. The core knows no DDS.
encircle_add_library(NAME nbv_core
  SOURCES src/fusion.cpp src/nbv.cpp src/planner.cpp src/realise.cpp src/stereo_rig.cpp
  PUBLIC_DEPS encircle::core encircle::geometry encircle::stereo_core Eigen3::Eigen)

# The binding on the stereo topics (StereoTargets in; fused estimates, base goal, pan command out).
encircle_add_component(NAME nbv_planner SOURCES src/nbv_planner_component.cpp
  DEPS encircle::nbv_core encircle::dds_geometry)
