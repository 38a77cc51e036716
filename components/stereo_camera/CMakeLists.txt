# stereo_camera — the real stereo rig (issue 11, seed 001 §7): two of the camera core's sources
# (V4L2 device, video file, image folder; components/camera) paired by capture stamp, rectified
# with the stereo calibration (geometry::StereoPair's maps), JPEG-encoded. The core knows nothing
# of DDS; stereo_camera_component.cpp publishes the rectified pair on the stereo topics.
encircle_add_library(NAME stereo_camera_core
  SOURCES src/stereo_camera.cpp
  PUBLIC_DEPS encircle::camera_core encircle::geometry opencv_core
  PRIVATE_DEPS opencv_imgproc)

encircle_add_component(NAME stereo_camera SOURCES src/stereo_camera_component.cpp
  DEPS encircle::stereo_camera_core encircle::dds_geometry)
