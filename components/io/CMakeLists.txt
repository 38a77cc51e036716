# encircle::io — the file formats and file-system helpers shared by cores, tools and benchmarks:
# CSV tables written row by row (shortest round-trip numbers), JSON documents through
# nlohmann-json (errors naming file, line and column), image folders listed in natural order, and
# the size an encoded JPEG/PNG declares (read before decoding).
# Beside encircle::core in the layering: no DDS, no OpenCV, no simulation.
find_package(nlohmann_json 3.10 REQUIRED)
encircle_add_library(NAME io
  SOURCES
    src/csv.cpp
    src/json.cpp
    src/image_folder.cpp
    src/image_header.cpp
  PUBLIC_DEPS encircle::core nlohmann_json::nlohmann_json)
