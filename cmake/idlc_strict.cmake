# Runs idlc on one file and fails on any diagnostic: the build's "IDL warnings are errors".
# Usage: cmake -DIDLC=... -DOUT=... -DINC=... -DFILE=... -P idlc_strict.cmake
execute_process(
  COMMAND ${IDLC} -I ${INC} -o ${OUT} ${FILE}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT "${out}${err}" STREQUAL "")
  message(FATAL_ERROR "idlc ${FILE} (exit ${rc}) — IDL diagnostics are errors:\n${out}${err}")
endif()
