# Configures the probe project once per case and checks the outcome (cmake -P script).
#   clean            robot -> robot, simulation -> robot, evaluation -> simulation: configures
#   direct           a robot library links a simulation library: fails naming both
#   transitive       robot -> robot -> (private) simulation: fails, with the chain
#   evaluation       a robot library links an evaluation library: fails
#   sim_on_eval      a simulation library links an evaluation library: fails
function(configure_case name out_rc out_log)
  set(dir "${PROBE_BINARY_DIR}/${name}")
  file(REMOVE_RECURSE "${dir}")
  execute_process(
    COMMAND ${CMAKE_COMMAND} -S "${PROBE_SOURCE_DIR}" -B "${dir}" -G "${PROBE_GENERATOR}"
      "-DCMAKE_CXX_COMPILER=${PROBE_CXX_COMPILER}" "-DENCIRCLE_HELPERS=${ENCIRCLE_HELPERS}"
      "-DPROBE_CASE=${name}"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(${out_rc} "${rc}" PARENT_SCOPE)
  set(${out_log} "${out}${err}" PARENT_SCOPE)
endfunction()

set(failures "")
configure_case(clean rc log)
if(NOT rc EQUAL 0)
  string(APPEND failures "\nclean: the check fired on a clean link graph:\n${log}")
endif()

# case;expected text (every piece must appear in the error)
set(cases
  "direct|robot library encircle_robot_lib links simulation library encircle_sim_lib"
  "transitive|robot library encircle_robot_lib links simulation library encircle_sim_lib (encircle_robot_lib -> encircle_robot_mid -> encircle_sim_lib)"
  "evaluation|robot library encircle_robot_lib links evaluation library encircle_eval_lib"
  "sim_on_eval|simulation library encircle_sim_lib links evaluation library encircle_eval_lib")
foreach(entry ${cases})
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 expected)
  configure_case(${name} rc log)
  # The message is wrapped by CMake: compare with whitespace collapsed.
  string(REGEX REPLACE "[ \t\r\n]+" " " flat "${log}")
  string(FIND "${flat}" "${expected}" at)
  string(FIND "${flat}" "encircle layering violated" headline)
  if(rc EQUAL 0)
    string(APPEND failures "\n${name}: configure succeeded; the check did not fire")
  elseif(at EQUAL -1 OR headline EQUAL -1)
    string(APPEND failures "\n${name}: failed without the expected message '${expected}':\n${log}")
  endif()
endforeach()

if(failures)
  message(FATAL_ERROR "layering check test failed:${failures}")
endif()
message(STATUS "layering check: clean graph configures; 4 violations fail naming both libraries")
