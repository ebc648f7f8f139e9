# Runs `${CLI} tune --study` on a copy of a study file and checks its exit code and output:
#   STUDY      the study file, or TEMPLATE for what `${CLI} study --template` prints
#   SET        '|'-separated key=value (value as JSON) set at the top level of the copy,
#              e.g. strategy="oracle"|oracle_budget=40 (a test runs a slow example cheaply)
#   REMOVE     '|'-separated top-level keys removed from the copy
#   ARGS       '|'-separated further arguments of tune (e.g. --json)
#   EXIT_CODE  the expected exit code; REGEX what stdout and stderr together must match
#   WORKDIR, NAME: the copy is ${WORKDIR}/${NAME}.json
# Usage: cmake -DCLI=… -DSTUDY=… [-DSET=…] [-DREMOVE=…] [-DARGS=…] -DEXIT_CODE=… -DREGEX=…
#        -DWORKDIR=… -DNAME=… -P tune_study.cmake
if(STUDY STREQUAL "TEMPLATE")
  execute_process(COMMAND ${CLI} study --template RESULT_VARIABLE rc OUTPUT_VARIABLE study
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "study --template exited ${rc}: ${err}")
  endif()
else()
  file(READ "${STUDY}" study)
endif()
string(JSON type ERROR_VARIABLE json_error TYPE "${study}")
if(json_error OR NOT type STREQUAL "OBJECT")
  message(FATAL_ERROR "${STUDY} is not a JSON object: ${json_error}")
endif()
if(SET)
  string(REPLACE "|" ";" set_list "${SET}")
  foreach(item IN LISTS set_list)
    string(FIND "${item}" "=" eq)
    string(SUBSTRING "${item}" 0 ${eq} key)
    math(EXPR value_start "${eq} + 1")
    string(SUBSTRING "${item}" ${value_start} -1 value)
    string(JSON study SET "${study}" "${key}" "${value}")
  endforeach()
endif()
if(REMOVE)
  string(REPLACE "|" ";" remove_list "${REMOVE}")
  foreach(key IN LISTS remove_list)
    # (REMOVE of a missing key would set the result to ...-NOTFOUND: look first.)
    string(JSON type ERROR_VARIABLE missing TYPE "${study}" "${key}")
    if(NOT missing)
      string(JSON study REMOVE "${study}" "${key}")
    endif()
  endforeach()
endif()
set(copy "${WORKDIR}/${NAME}.json")
file(WRITE "${copy}" "${study}\n")
string(REPLACE "|" ";" arg_list "${ARGS}")
include(${CMAKE_CURRENT_LIST_DIR}/../timeout_scale.cmake)
flextune_scaled_timeout(timeout_s 250)
execute_process(COMMAND ${CLI} tune --study "${copy}" ${arg_list}
  WORKING_DIRECTORY ${WORKDIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${timeout_s})
message("study: ${study}\nexit: ${rc}\nstdout: ${out}\nstderr: ${err}")
if(NOT rc EQUAL EXIT_CODE)
  message(FATAL_ERROR "expected exit code ${EXIT_CODE}, got ${rc}")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "output does not match: ${REGEX}")
endif()
