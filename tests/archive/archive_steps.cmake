# Steps the archive's scripts share: run() a command (failing the test on a non-zero exit,
# its stdout kept in last_out), json_field() one field of a JSON line.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    TIMEOUT 240)
  message("${ARGN}\nexit: ${rc}\nstdout: ${out}\nstderr: ${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGN}")
  endif()
  set(last_out "${out}" PARENT_SCOPE)
endfunction()

function(json_field var json)
  string(JSON value GET "${json}" ${ARGN})
  set(${var} "${value}" PARENT_SCOPE)
endfunction()

function(expect_equal what got want)
  if(NOT "${got}" STREQUAL "${want}")
    message(FATAL_ERROR "${what}: ${got}, expected ${want}")
  endif()
endfunction()
