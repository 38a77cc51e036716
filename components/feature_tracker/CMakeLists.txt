# encircle::feature_tracker_core — the CoSLAM front-end tracker (seed 000 §III-A, §III-A.2):
# bucketed FAST detection, pyramidal Lucas–Kanade with reused pyramids, BRIEF re-check of
# every track against false tracks near occlusion boundaries, motion / eigenvalue / error /
# forward–backward gates. Robot-side: plain C++ on OpenCV; no DDS, nothing of the evaluation.
encircle_add_library(NAME feature_tracker_core
  SOURCES
    src/options.cpp
    src/brief.cpp
    src/detection.cpp
    src/tracker.cpp
  PUBLIC_DEPS encircle::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_features2d opencv_video)
# encircle::marker_detector — the AR-tag (ArUco) detector (markers.hpp): the corners that fix
# CoSLAM's scale and world frame. Robot-side and small: feature_tracker sends the corners from
# the robot (distributed CoSLAM) without linking the back-end; coslam_core uses it on its image
# path.
encircle_add_library(NAME marker_detector
  SOURCES src/markers.cpp
  PUBLIC_DEPS encircle::core Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_aruco)
# encircle::feature_tracker_eval — evaluation layer (never linked by a robot-side target): the
# ground-truth track evaluator (evaluation.hpp), the synthetic occlusion scene it is tested on
# (occlusion_scene.hpp) and the offline tool core behind `encircle track` (offline.hpp: video
# file or image folder → CSV).
encircle_add_library(NAME feature_tracker_eval LAYER evaluation
  SOURCES
    src/evaluation.cpp
    src/occlusion_scene.cpp
    src/offline.cpp
  PUBLIC_DEPS encircle::feature_tracker_core opencv_core
  PRIVATE_DEPS encircle::io opencv_imgproc opencv_imgcodecs opencv_videoio)
# TrackerFrame -> msg::FeatureTracks (DDS side), for the component and the bandwidth figures;
# the packed msg::TrackSet codec (track_set.hpp) shared by feature_tracker, sync and coslam.
encircle_add_library(NAME feature_tracker_msg SOURCES src/to_msg.cpp src/track_set.cpp
  PUBLIC_DEPS encircle::feature_tracker_core encircle::dds)
# Component binding (DDS).
encircle_add_component(NAME feature_tracker SOURCES src/feature_tracker_component.cpp DEPS encircle::feature_tracker_msg encircle::image_decode encircle::marker_detector)
