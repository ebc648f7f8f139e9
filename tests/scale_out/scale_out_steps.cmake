# The steps the scale-out scripts share (included by job_array.cmake, mpi_identical.cmake):
# run() a command in WORKDIR, failing the test on a non-zero exit (its output kept in
# last_out), and same() two files of WORKDIR byte for byte.
function(run)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY ${WORKDIR}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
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
