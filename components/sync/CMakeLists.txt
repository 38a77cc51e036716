# encircle::sync_core — the approximate-time synchronizer of N camera streams (ROS
# message_filters' ApproximateTime policy plus a silence timeout, drop counters and out-of-order
# rejection; seed 000 §III-A.1). Plain C++, no DDS, no OpenCV.
encircle_add_library(NAME sync_core
  SOURCES
    src/approximate_time_policy.cpp
    src/sync_types.cpp
  PUBLIC_DEPS encircle::core)

# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME sync SOURCES src/sync_component.cpp DEPS encircle::sync_core encircle::feature_tracker_msg)
