# Runs ${CLI} with ${ARGS} ('|'-separated); succeeds only when it exits non-zero AND its stderr/stdout match ${REGEX}.
# Used for bad-input tests, where both the failure and the message are the contract.
string(REPLACE "|" ";" arg_list "${ARGS}")
execute_process(COMMAND ${CLI} ${arg_list}
  WORKING_DIRECTORY ${WORKDIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 100)
message("exit: ${rc}\nstdout: ${out}\nstderr: ${err}")
if(rc EQUAL 0)
  message(FATAL_ERROR "expected a non-zero exit")
endif()
if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "the command did not exit normally: ${rc}")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "output does not match: ${REGEX}")
endif()
