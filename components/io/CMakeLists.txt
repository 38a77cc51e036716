# encircle::io — the file formats and file-system helpers shared by cores, tools and benchmarks:
# CSV tables written row by row (shortest round-trip numbers), JSON documents through
# nlohmann-json (errors naming file, line and column), image folders listed in natural order, and
# the size an encoded JPEG/PNG declares (read before decoding).
# Beside encircle::core in the layering: no DDS, no OpenCV, no simulation.
# encircle::image_decode (beside it, OpenCV's core and imgcodecs, no DDS): the one decoder of
# CompressedImage bytes, with the declared size checked before decoding (image_decode.hpp).
find_package(nlohmann_json 3.10 REQUIRED)
encircle_add_library(NAME io
  SOURCES
    src/csv.cpp
    src/json.cpp
    src/image_folder.cpp
    src/image_header.cpp
  PUBLIC_DEPS encircle::core nlohmann_json::nlohmann_json)
encircle_add_library(NAME image_decode
  SOURCES src/image_decode.cpp
  PUBLIC_DEPS encircle::io opencv_core
  PRIVATE_DEPS opencv_imgcodecs)
