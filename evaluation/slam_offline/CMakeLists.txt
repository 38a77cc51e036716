# encircle::slam_offline — `encircle slam RECORDING --out DIR`: CoSLAM on an MCAP recording (the
# original CoSLAM's offline use on pre-recorded sequences), writing poses, dynamic points and the
# static map, and judging the run against the recorded ground truth with the metrics' SLAM
# definitions plus the CoSLAM evaluation's pixel labels. See README.md. Evaluation layer: an
# offline tool (it links the simulation's metrics), never part of what runs on a robot.
encircle_add_library(NAME slam_offline
  SOURCES
    src/recording.cpp
    src/slam_offline.cpp
  PUBLIC_DEPS encircle::coslam_core encircle::metrics_core
  PRIVATE_DEPS encircle::bag encircle::dds_geometry encircle::io fmt::fmt opencv_core opencv_imgcodecs)
