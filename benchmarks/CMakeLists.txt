# One folder per benchmarked component; each has its own CMakeLists.txt.
# (Globbed here rather than with encircle_add_subdirectories(benchmarks): that helper globs
# relative to the calling folder, so from benchmarks/ it would look in benchmarks/benchmarks.)
file(GLOB children RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT children)
foreach(child ${children})
  if(ENCIRCLE_ONLY_DIRS AND NOT child IN_LIST ENCIRCLE_ONLY_DIRS)
    continue()
  endif()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt")
    add_subdirectory(${child})
  endif()
endforeach()
