# Runs ${CLI} with ${ARGS} ('|'-separated); succeeds only when it exits with ${EXIT_CODE}
# (the README's contract: 2 bad input, 3 unstable, 1 a file that cannot be read or
# written) AND its stderr/stdout match ${REGEX}. Used for bad-input tests, where the
# failure, its code and the message are all the contract.
string(REPLACE "|" ";" arg_list "${ARGS}")
include(${CMAKE_CURRENT_LIST_DIR}/timeout_scale.cmake)
flextune_scaled_timeout(timeout_s 100)
execute_process(COMMAND ${CLI} ${arg_list}
  WORKING_DIRECTORY ${WORKDIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${timeout_s})
message("exit: ${rc}\nstdout: ${out}\nstderr: ${err}")
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a non-zero exit")
endif()
if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "the command did not exit normally: ${rc}")
endif()
if(NOT rc EQUAL EXIT_CODE)
  message(FATAL_ERROR "expected exit code ${EXIT_CODE}, got ${rc}")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "output does not match: ${REGEX}")
endif()
