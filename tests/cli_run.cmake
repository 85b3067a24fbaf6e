# Helpers of the CLI tests run by CTest with `cmake -P` (tests/evaluation/*.cmake,
# tests/apps/*.cmake); they run "${LDVCAL}", the built executable the script is given.
#   ldvcal_run(ARGS...)      must succeed; its stderr is shown if it does not.
#   ldvcal_run_bad(ARGS...)  must fail with exactly one line on stderr (issue #8's contract).

function(ldvcal_run)
  execute_process(COMMAND "${LDVCAL}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "'${ARGN}' failed (${rc}): ${err}")
  endif()
endfunction()

function(ldvcal_run_bad)
  execute_process(COMMAND "${LDVCAL}" ${ARGN} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  string(STRIP "${err}" err)
  string(FIND "${err}" "\n" newline)
  if(rc EQUAL 0 OR err STREQUAL "" OR NOT newline EQUAL -1)
    message(FATAL_ERROR "'${ARGN}': status ${rc}, stderr '${err}' (want one line and a failure)")
  endif()
  message(STATUS "rejected as expected: ${err}")
endfunction()
