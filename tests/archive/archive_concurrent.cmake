# Two processes appending to one archive at the same time lose nothing: each writes 1500
# records one at a time (a lock and a write each), then a third process finds all 3000.
# execute_process runs its COMMANDs together (as a pipeline), so both writers start at
# once; how their appends interleave does not matter to the verdict.
#   cmake -DTOOL=archive_tool -DWORK=dir -P archive_concurrent.cmake
set(STEP_TIMEOUT_S 240)
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
set(a ${WORK}/concurrent.ftarc)
file(REMOVE ${a})
run(${TOOL} write ${a} 1 0)  # created first, so that neither writer creates it
execute_process(COMMAND ${TOOL} write ${a} 1500 1 COMMAND ${TOOL} write ${a} 1500 2
  RESULTS_VARIABLE codes TIMEOUT ${STEP_TIMEOUT_S})
expect_equal("the writers' exit codes" "${codes}" "0;0")
run(${TOOL} check ${a} 1500 1)
run(${TOOL} check ${a} 1500 2)
run(${TOOL} count ${a} 3001)
