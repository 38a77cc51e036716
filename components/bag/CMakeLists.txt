# encircle::bag — the recording container: MCAP files (https://mcap.dev/spec) of serialized DDS
# samples, with omgidl schemas so a recording is self-describing; crash-safe chunking and a
# recovering reader. Plain C++: no DDS. See docs/bag-format.md.
encircle_add_library(NAME bag EXPORTED
  SOURCES
    src/mcap.cpp
    src/bag_writer.cpp
    src/bag_reader.cpp
    src/reader_file.cpp
    src/reader_records.cpp
    src/reader_index.cpp
    src/reader_recovery.cpp
    src/message_cursor.cpp
  PUBLIC_DEPS encircle::core
  PRIVATE_DEPS encircle::introspection)
# zstd chunk compression when Debian's libzstd-dev is installed (it is on the dev machines);
# without it the writer refuses Compression::kZstd and the reader reports such chunks.
find_package(zstd CONFIG QUIET)
if(TARGET zstd::libzstd_shared)
  target_link_libraries(encircle_bag PRIVATE zstd::libzstd_shared)
  target_compile_definitions(encircle_bag PRIVATE ENCIRCLE_BAG_HAVE_ZSTD=1)
else()
  message(STATUS "encircle bag: zstd not found, recordings use uncompressed chunks only")
endif()
