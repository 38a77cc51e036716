# camera — frame sources (V4L2 device, video file, image folder) through OpenCV, capture stamps,
# pacing, JPEG encoding, dropped-frame counting and recovery (seed 000 §III-A.1). The core knows
# nothing of DDS; camera_component.cpp binds it to topics and publishes the calibration file
# (geometry::load_calibration, ROS camera_info YAML) through dds::to_camera_info.
encircle_add_library(NAME camera_core
  SOURCES
    src/jpeg.cpp
    src/sources.cpp
    src/camera.cpp
  PUBLIC_DEPS encircle::core opencv_core
  PRIVATE_DEPS encircle::io encircle::image_decode opencv_imgcodecs opencv_videoio Threads::Threads)

encircle_add_component(NAME camera SOURCES src/camera_component.cpp
  DEPS encircle::camera_core encircle::dds_geometry)
