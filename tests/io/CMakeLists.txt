encircle_add_test(NAME test_io
  SOURCES test_csv.cpp test_json.cpp test_image_folder.cpp test_image_header.cpp test_image_decode.cpp
  DEPS encircle::io encircle::image_decode encircle::test_common opencv_core opencv_imgproc opencv_imgcodecs)
