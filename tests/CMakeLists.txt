# One folder per component or framework part; each has its own CMakeLists.txt.
encircle_add_subdirectories(.)
