# Runs ${CLI} with ${ARGS} ('|'-separated); succeeds only when it exits with 0 AND its
# stdout matches ${REGEX} (commands whose success and output are both the contract, such
# as help and --version).
string(REPLACE "|" ";" arg_list "${ARGS}")
include(${CMAKE_CURRENT_LIST_DIR}/timeout_scale.cmake)
flextune_scaled_timeout(timeout_s 100)
execute_process(COMMAND ${CLI} ${arg_list}
  WORKING_DIRECTORY ${WORKDIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${timeout_s})
message("exit: ${rc}\nstdout: ${out}\nstderr: ${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "expected exit code 0, got ${rc}")
endif()
if(NOT "${out}" MATCHES "${REGEX}")
  message(FATAL_ERROR "stdout does not match: ${REGEX}")
endif()
