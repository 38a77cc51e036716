# calibration — the core of `encircle calibrate mono|stereo|hand-eye` (issue 11, seed 001 §7):
# chessboard corners, cv::calibrateCamera, cv::stereoCalibrate + cv::stereoRectify, and
# cv::calibrateHandEye, written in the ROS camera_info YAML format (components/geometry) and
# stereo.yaml. No DDS; not a component (a library the CLI links).
encircle_add_library(NAME calibration
  SOURCES src/calibration.cpp
  PUBLIC_DEPS encircle::geometry Eigen3::Eigen
  PRIVATE_DEPS encircle::io opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs yaml-cpp)
