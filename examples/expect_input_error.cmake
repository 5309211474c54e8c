# cmake -DPROGRAM=EXE -DMESH=FILE -DR=TEXT [-DIDS=LIST] -P expect_input_error.cmake
# Passes when `EXE FILE TEXT [LIST]` exits with exactly 2 (bad input; WILL_FAIL would also accept
# a crash) and prints one line "error: ..." on stderr.
set(command "${PROGRAM}" "${MESH}" "${R}")
if(DEFINED IDS)
  list(APPEND command "${IDS}")
endif()
execute_process(COMMAND ${command} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code STREQUAL "2")
  message(FATAL_ERROR "exit code '${code}', expected 2\nstdout: ${out}\nstderr: ${err}")
endif()
if(NOT err MATCHES "^error: [^\n]+\n$")
  message(FATAL_ERROR "stderr is not one line 'error: ...':\n${err}")
endif()
message(STATUS "exit 2: ${err}")
