# encircle::coslam_eval — CoSLAM judged against ground truth on a scripted, rendered sequence:
# world_sim moves the robots and the target, sim_camera renders every view with per-pixel
# labels, coslam_core processes the frame sets (no DDS). Evaluation layer: it links the robot-side
# core and the simulation; nothing robot-side links it (docs/architecture.md, "Layers").
encircle_add_library(NAME coslam_eval
  SOURCES src/evaluation.cpp
  PUBLIC_DEPS encircle::coslam_core
  PRIVATE_DEPS encircle::sim_camera_core encircle::world_sim_core encircle::geometry opencv_core)
