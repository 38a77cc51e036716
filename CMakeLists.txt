cmake_minimum_required(VERSION 3.25)
project(encircle VERSION 0.1.0 LANGUAGES C CXX)

# encircle: multi-robot CoSLAM target orbiting and mobile stereo NBV on Cyclone DDS.
# One target per component library, one `encircle` executable; see docs/architecture.md.

option(ENCIRCLE_WERROR "Treat compiler and idlc warnings as errors (CI)" OFF)
option(ENCIRCLE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ENCIRCLE_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(ENCIRCLE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(EncircleHelpers)

find_package(CycloneDDS REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio features2d calib3d video aruco)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# Where the shipped QoS profiles and Cyclone configs live, for binaries run from the build tree.
set(ENCIRCLE_SOURCE_QOS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/qos")
set(ENCIRCLE_LOOPBACK_CONFIG "${CMAKE_CURRENT_SOURCE_DIR}/qos/cyclonedds-loopback.xml")

if(ENCIRCLE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

add_subdirectory(idl)
# Framework first, then every component / simulation folder that has a CMakeLists.txt.
add_subdirectory(components/core)
foreach(framework_dir components/geometry components/dds components/runtime)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${framework_dir}/CMakeLists.txt")
    add_subdirectory(${framework_dir})
  endif()
endforeach()
# Then the layers in dependency order (docs/architecture.md, "Layers"): robot-side components,
# the simulation, the evaluation harnesses; encircle_check_layering() below enforces the order.
encircle_add_subdirectories(components SKIP "^(core|geometry|dds|runtime)$")
encircle_add_subdirectories(simulation)
encircle_add_subdirectories(evaluation)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt")
  add_subdirectory(tools)
endif()
# Fuzz harnesses (fuzz/CMakeLists.txt): libFuzzer binaries with ENCIRCLE_FUZZ (preset `fuzz`),
# otherwise corpus replays run by ctest.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt")
  add_subdirectory(fuzz)
endif()
if(ENCIRCLE_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt")
  add_subdirectory(benchmarks)
endif()
if(ENCIRCLE_BUILD_TESTS)
  add_subdirectory(tests)
endif()

encircle_install_package()
encircle_check_layering()
