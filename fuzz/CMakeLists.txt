# Fuzz harnesses for every parser that sees bytes from outside (issue 14, "Untrusted input, fuzzed";
# docs/testing.md "Fuzzing"). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput and is built
# one of two ways:
# - ENCIRCLE_FUZZ=ON (preset `fuzz`, clang): a libFuzzer binary (-fsanitize=fuzzer), coverage-
#   guided; scripts/fuzz runs each for a while and prints executions and coverage.
# - otherwise (gcc, every other preset): linked with replay_main.cpp, and ctest runs it on its seed
#   corpus (fuzz/corpus/<name>), its regression inputs (fuzz/regressions/<name>, every crash ever
#   found) and 300 deterministic mutants of each: test fuzz.<name>.
# The seeds are made by fuzz_make_seeds (target fuzz_seeds) from the project's own encoders.
option(ENCIRCLE_FUZZ "Build the fuzz harnesses as libFuzzer binaries (clang)" OFF)
set(ENCIRCLE_FUZZ_MUTATIONS 300 CACHE STRING "Mutants per input in the fuzz.<name> ctest runs")
set(fuzz_dir "${CMAKE_CURRENT_SOURCE_DIR}")

if(ENCIRCLE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ENCIRCLE_FUZZ needs clang (libFuzzer): configure with the `fuzz` preset")
  endif()
  enable_testing()
endif()

add_custom_target(fuzzers)

# encircle_add_fuzzer(NAME n DEPS libs... [DEFINITIONS defs...])
function(encircle_add_fuzzer)
  cmake_parse_arguments(A "" "NAME" "DEPS;DEFINITIONS" ${ARGN})
  set(target fuzz_${A_NAME})
  if(ENCIRCLE_FUZZ)
    add_executable(${target} fuzz_${A_NAME}.cpp)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} fuzz_${A_NAME}.cpp replay_main.cpp)
    target_compile_definitions(${target} PRIVATE ${A_DEFINITIONS})
  endif()
  target_link_libraries(${target} PRIVATE ${A_DEPS})
  target_compile_definitions(${target} PRIVATE ENCIRCLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  encircle_set_warnings(${target})
  add_dependencies(fuzzers ${target})
  set(inputs "${fuzz_dir}/corpus/${A_NAME}")
  if(EXISTS "${fuzz_dir}/regressions/${A_NAME}")
    list(APPEND inputs "${fuzz_dir}/regressions/${A_NAME}")
  endif()
  if(ENCIRCLE_FUZZ)
    # A short coverage-guided run on a scratch copy of the corpus (libFuzzer adds to its first dir).
    add_test(NAME fuzz.${A_NAME}
      COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
        $<TARGET_FILE:${target}> -max_total_time=20 -timeout=10 -rss_limit_mb=2048 ${inputs})
  elseif(ENCIRCLE_BUILD_TESTS)
    add_test(NAME fuzz.${A_NAME}
      COMMAND ${target} --mutations ${ENCIRCLE_FUZZ_MUTATIONS} --seed 1 ${inputs})
    set_tests_properties(fuzz.${A_NAME} PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
endfunction()

encircle_add_fuzzer(NAME cdr DEPS encircle::introspection)
encircle_add_fuzzer(NAME json_cdr DEPS encircle::introspection)
encircle_add_fuzzer(NAME idl DEPS encircle::introspection)
encircle_add_fuzzer(NAME mcap DEPS encircle::bag encircle::introspection)
encircle_add_fuzzer(NAME yaml_files DEPS encircle::geometry encircle::dds)
encircle_add_fuzzer(NAME natnet DEPS encircle::mocap_core)
encircle_add_fuzzer(NAME create_stream DEPS encircle::create_base_core)
encircle_add_fuzzer(NAME compressed_image DEPS encircle::image_decode)
if(ENCIRCLE_FUZZ)
  encircle_add_fuzzer(NAME manifest DEPS encircle::runtime)
else()
  # The replay build links every component and validates what parses.
  encircle_add_fuzzer(NAME manifest DEPS encircle::components DEFINITIONS ENCIRCLE_FUZZ_VALIDATE)
endif()

if(NOT ENCIRCLE_FUZZ)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE encircle::bag encircle::introspection
    encircle::geometry encircle::mocap_core encircle::create_base_core opencv_core opencv_imgcodecs)
  encircle_set_warnings(fuzz_make_seeds)
  add_custom_target(fuzz_seeds
    COMMAND fuzz_make_seeds "${PROJECT_SOURCE_DIR}" "${fuzz_dir}/corpus"
    DEPENDS fuzz_make_seeds
    COMMENT "Writing the fuzz seed corpus into fuzz/corpus")
endif()
