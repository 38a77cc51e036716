# Build helpers shared by every target: warnings in one place, one way to add a library,
# a component, a test.
include_guard(GLOBAL)

# Warnings for every target of the project (-Werror in CI via ENCIRCLE_WERROR).
function(encircle_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic
      -Wcast-align -Woverloaded-virtual -Wformat=2 -Wimplicit-fallthrough>
    # GCC 12 false positives on std::string concatenation at -O3 (GCC PR 105329); clang has no
    # such option (the `fuzz` preset builds with clang)
    $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-restrict>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>)
  if(ENCIRCLE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(ENCIRCLE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# ---- Layers (docs/architecture.md, "Layers") ---------------------------------------------------
# Every library carries the target property ENCIRCLE_LAYER:
#   robot       components/ and idl/: what runs on a robot or the base station (and the vocabulary)
#   simulation  simulation/: the simulated world, cameras and the run's metrics
#   evaluation  evaluation/: harnesses that judge robot-side code against ground truth
#   tool, benchmark, test   tools/, benchmarks/, tests/: may link anything (not checked)
# encircle_check_layering() (called at the end of the top-level CMakeLists.txt) fails the
# configure when a library's link closure reaches a layer it must not depend on:
set(ENCIRCLE_LAYER_FORBIDS_robot simulation evaluation)
set(ENCIRCLE_LAYER_FORBIDS_simulation evaluation)

# The layer of libraries defined in the calling folder: from its first path component.
function(encircle_default_layer out_var)
  file(RELATIVE_PATH rel "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}")
  string(REGEX REPLACE "/.*" "" top "${rel}")
  set(layer "")
  if(top STREQUAL "components" OR top STREQUAL "idl")
    set(layer robot)
  elseif(top STREQUAL "simulation")
    set(layer simulation)
  elseif(top STREQUAL "evaluation")
    set(layer evaluation)
  elseif(top STREQUAL "tools")
    set(layer tool)
  elseif(top STREQUAL "benchmarks")
    set(layer benchmark)
  elseif(top STREQUAL "tests")
    set(layer test)
  endif()
  set(${out_var} "${layer}" PARENT_SCOPE)
endfunction()

# encircle_set_layer(target layer): for libraries not made by encircle_add_library().
function(encircle_set_layer target layer)
  set(known robot simulation evaluation tool benchmark test)
  if(NOT layer IN_LIST known)
    message(FATAL_ERROR "encircle_set_layer(${target} ${layer}): the layer must be one of ${known}")
  endif()
  set_property(TARGET ${target} PROPERTY ENCIRCLE_LAYER ${layer})
  set_property(GLOBAL APPEND PROPERTY ENCIRCLE_LAYERED_TARGETS ${target})
endfunction()

# The project targets a target links, directly (LINK_LIBRARIES, INTERFACE_LINK_LIBRARIES), with
# aliases resolved; imported (third-party) targets and generator expressions other than
# $<LINK_ONLY:...> (what a static library's private dependency becomes) are left out.
function(_encircle_direct_links target out_var)
  get_target_property(type ${target} TYPE)
  set(items "")
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(direct ${target} LINK_LIBRARIES)
    if(direct)
      list(APPEND items ${direct})
    endif()
  endif()
  get_target_property(iface ${target} INTERFACE_LINK_LIBRARIES)
  if(iface)
    list(APPEND items ${iface})
  endif()
  set(out "")
  foreach(item ${items})
    if(item MATCHES "^\\$<LINK_ONLY:(.+)>$")
      set(item "${CMAKE_MATCH_1}")
    endif()
    if(item MATCHES "^\\$<" OR item MATCHES "^::@" OR NOT TARGET "${item}")
      continue()
    endif()
    get_target_property(aliased "${item}" ALIASED_TARGET)
    if(aliased)
      set(item "${aliased}")
    endif()
    get_target_property(imported "${item}" IMPORTED)
    if(NOT imported)
      list(APPEND out "${item}")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES out)
  set(${out_var} "${out}" PARENT_SCOPE)
endfunction()

# Fails the configure listing every library whose link closure reaches a forbidden layer, with
# the chain of links that does it.
function(encircle_check_layering)
  get_property(targets GLOBAL PROPERTY ENCIRCLE_LAYERED_TARGETS)
  set(problems "")
  foreach(t ${targets})
    get_target_property(layer ${t} ENCIRCLE_LAYER)
    set(forbidden ${ENCIRCLE_LAYER_FORBIDS_${layer}})
    if(NOT forbidden)
      continue()
    endif()
    # Breadth-first over the link closure, remembering how each target was reached.
    set(queue ${t})
    set(seen ${t})
    set(path_${t} ${t})
    while(queue)
      list(POP_FRONT queue cur)
      _encircle_direct_links(${cur} links)
      foreach(dep ${links})
        if(dep IN_LIST seen)
          continue()
        endif()
        list(APPEND seen ${dep})
        set(path_${dep} "${path_${cur}} -> ${dep}")
        get_target_property(dep_layer ${dep} ENCIRCLE_LAYER)
        if(dep_layer AND dep_layer IN_LIST forbidden)
          string(APPEND problems "\n  ${layer} library ${t} links ${dep_layer} library ${dep}"
                                 " (${path_${dep}})")
        endif()
        list(APPEND queue ${dep})
      endforeach()
    endwhile()
  endforeach()
  list(LENGTH targets count)
  if(problems)
    message(FATAL_ERROR "encircle layering violated:${problems}\n"
      "Robot-side code (components/) must not depend on simulation/ or evaluation/, nor "
      "simulation/ on evaluation/ (docs/architecture.md, \"Layers\").")
  endif()
  message(STATUS "encircle layering: ${count} libraries checked, no robot-side library reaches "
                 "the simulation or the evaluation layer")
endfunction()

# encircle_add_library(NAME n SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...] [EXPORTED]
#                      [LAYER robot|simulation|evaluation|tool|benchmark|test])
# Creates target encircle_<n> with alias encircle::<n>; headers in include/ next to the caller.
# LAYER defaults to the folder's (encircle_default_layer).
function(encircle_add_library)
  cmake_parse_arguments(A "EXPORTED" "NAME;LAYER" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(t encircle_${A_NAME})
  add_library(${t} STATIC ${A_SOURCES})
  add_library(encircle::${A_NAME} ALIAS ${t})
  if(NOT A_LAYER)
    encircle_default_layer(A_LAYER)
  endif()
  if(A_LAYER)
    encircle_set_layer(${t} ${A_LAYER})
  endif()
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
