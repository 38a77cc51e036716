# encircle calibrate's core (no DDS): mono and stereo on OpenCV's real chessboard samples
# (opencv-doc), the files read back by PyYAML (check_calibration_files.py), bad input, hand-eye
# on synthetic pose pairs.
encircle_add_test(NAME test_calibration
  SOURCES test_calibration.cpp
  DEPS encircle::calibration encircle::test_common yaml-cpp opencv_core opencv_imgcodecs
       opencv_imgproc opencv_calib3d)
