# A tiny out-of-tree project using an installed encircle: the typed DDS layer and the IDL types.
cmake_minimum_required(VERSION 3.25)
project(encircle_consumer LANGUAGES C CXX)
find_package(encircle REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE encircle::dds)
target_compile_definitions(consumer PRIVATE QOS_DIR="${encircle_QOS_DIR}")
