# One folder per benchmarked component; each has its own CMakeLists.txt.
encircle_add_subdirectories(benchmarks)
