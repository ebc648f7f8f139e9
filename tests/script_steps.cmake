# The steps the CMake -P test scripts share (tests/scale_out, tests/archive):
# run() a command, failing the test on a non-zero exit (its stdout kept in last_out), in
# WORKDIR when the script has one, with a timeout of STEP_TIMEOUT_S (default 120 s, times the test-time scale);
# same() two files of WORKDIR byte for byte; json_field() one field of a JSON text;
# expect_equal() two values.
if(NOT DEFINED STEP_TIMEOUT_S)
  set(STEP_TIMEOUT_S 120)
endif()
include(${CMAKE_CURRENT_LIST_DIR}/timeout_scale.cmake)
flextune_scaled_timeout(STEP_TIMEOUT_S ${STEP_TIMEOUT_S})

function(run)
  set(where)
  if(DEFINED WORKDIR)
    set(where WORKING_DIRECTORY ${WORKDIR})
  endif()
  execute_process(COMMAND ${ARGN} ${where}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${STEP_TIMEOUT_S})
  message("${ARGN}\nexit: ${rc}\nstdout: ${out}\nstderr: ${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGN}")
  endif()
  set(last_out "${out}" PARENT_SCOPE)
endfunction()

function(same a b)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORKDIR}/${a} ${WORKDIR}/${b}
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${a} and ${b} differ")
  endif()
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
