# Build helpers shared by every target: warnings in one place, one way to add a library,
# a component, a test.
include_guard(GLOBAL)

# Warnings for every target of the project (-Werror in CI via ENCIRCLE_WERROR).
function(encircle_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic
      -Wcast-align -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough
      -Wno-restrict>  # GCC 12 false positives on std::string concatenation at -O3 (GCC PR 105329)
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
  if(ENCIRCLE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(ENCIRCLE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# encircle_add_library(NAME n SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...] [EXPORTED])
# Creates target encircle_<n> with alias encircle::<n>; headers in include/ next to the caller.
function(encircle_add_library)
  cmake_parse_arguments(A "EXPORTED" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(t encircle_${A_NAME})
  add_library(${t} STATIC ${A_SOURCES})
  add_library(encircle::${A_NAME} ALIAS ${t})
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${A_NAME})
  target_compile_features(${t} PUBLIC cxx_std_20)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/include")
    target_include_directories(${t} PUBLIC
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endif()
  target_link_libraries(${t} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  encircle_set_warnings(${t})
  if(A_EXPORTED)
    install(TARGETS ${t} EXPORT encircleTargets
      ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
      LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/include")
      install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    endif()
  endif()
endfunction()

# encircle_add_component(NAME n SOURCES ... [DEPS ...])
# A deployable component: a library whose sources contain ENCIRCLE_REGISTER_COMPONENT(n, Class).
# Every component is linked into the `encircle` executable and registered at start-up.
function(encircle_add_component)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  encircle_add_library(NAME ${A_NAME}_component SOURCES ${A_SOURCES}
    PUBLIC_DEPS encircle::runtime ${A_DEPS})
  set_property(GLOBAL APPEND PROPERTY ENCIRCLE_COMPONENTS ${A_NAME})
endfunction()

# encircle_add_test(NAME n SOURCES ... [DEPS ...] [LABELS ...] [DDS])
# A GoogleTest binary; DDS tests get the loopback Cyclone config in their environment.
function(encircle_add_test)
  cmake_parse_arguments(A "DDS" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ENCIRCLE_BUILD_TESTS)
    return()
  endif()
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${A_NAME} PRIVATE
    ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ENCIRCLE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  encircle_set_warnings(${A_NAME})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(env "CYCLONEDDS_URI=file://${ENCIRCLE_LOOPBACK_CONFIG}")
  gtest_discover_tests(${A_NAME}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${A_TIMEOUT} LABELS "${A_LABELS}" ENVIRONMENT "${env}")
endfunction()

# Adds every immediate subfolder of DIR that has a CMakeLists.txt (sorted, deterministic).
# encircle_add_subdirectories(dir [SKIP regex]): folders matching the regex are added elsewhere.
function(encircle_add_subdirectories dir)
  cmake_parse_arguments(A "" "SKIP" "" ${ARGN})
  file(GLOB children RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/${dir}" "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*")
  list(SORT children)
  foreach(child ${children})
    if(A_SKIP AND child MATCHES "${A_SKIP}")
      continue()
    endif()
    # Developer convenience: -DENCIRCLE_ONLY_DIRS="sync;world_sim" limits the build to those
    # folders (plus the framework), e.g. while another folder is mid-edit.
    if(ENCIRCLE_ONLY_DIRS AND NOT child IN_LIST ENCIRCLE_ONLY_DIRS AND NOT child STREQUAL "support")
      continue()
    endif()
    if(ENCIRCLE_SKIP_DIRS AND child IN_LIST ENCIRCLE_SKIP_DIRS)
      continue()
    endif()
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${child}/CMakeLists.txt")
      add_subdirectory(${dir}/${child})
    endif()
  endforeach()
endfunction()

# Generates the source that registers every component with the registry; linked into `encircle`.
function(encircle_generate_component_registry out_var)
  get_property(comps GLOBAL PROPERTY ENCIRCLE_COMPONENTS)
  set(decls "")
  set(calls "")
  set(libs "")
  foreach(c ${comps})
    string(APPEND decls "void encircle_register_component_${c}(encircle::runtime::Registry&);\n")
    string(APPEND calls "  encircle_register_component_${c}(r);\n")
    list(APPEND libs encircle::${c}_component)
  endforeach()
  set(file "${CMAKE_CURRENT_BINARY_DIR}/component_registry.cpp")
  file(CONFIGURE OUTPUT "${file}" CONTENT
"// Generated by encircle_generate_component_registry(): every component of the build.
#include \"encircle/runtime/registry.hpp\"
${decls}
namespace encircle::runtime {
void register_all_components(Registry& r) {
  (void)r;
${calls}}
const Registry& component_registry() {
  static const Registry registry = [] {
    Registry r;
    register_all_components(r);
    return r;
  }();
  return registry;
}
}  // namespace encircle::runtime
")
  set(${out_var} "${file}" PARENT_SCOPE)
  set(ENCIRCLE_COMPONENT_LIBS "${libs}" PARENT_SCOPE)
endfunction()

function(encircle_install_package)
  include(CMakePackageConfigHelpers)
  install(EXPORT encircleTargets NAMESPACE encircle:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/encircle)
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/encircleConfig.cmake.in
    ${PROJECT_BINARY_DIR}/encircleConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/encircle
    PATH_VARS CMAKE_INSTALL_DATADIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/encircleConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/encircleConfig.cmake ${PROJECT_BINARY_DIR}/encircleConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/encircle)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/qos/ DESTINATION ${CMAKE_INSTALL_DATADIR}/encircle/qos)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/idl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/encircle/idl
    FILES_MATCHING PATTERN "*.idl")
endfunction()
