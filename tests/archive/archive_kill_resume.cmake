# The issue's restart goal: a tune --strategy oracle killed with SIGKILL mid-run, then
# rerun, runs none of what the first run had finished (oracle runs = the uninterrupted
# run's minus the K runs archived before the kill) and gives the uninterrupted answer,
# bit for bit. The kill comes when the archive holds K records (kill_when_archived polls
# it), so the verdict is on what was archived, not on when the kill fell.
#   cmake -DCLI=flextune -DKILLER=kill_when_archived -DWORK=dir -P archive_kill_resume.cmake
set(STEP_TIMEOUT_S 240)
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
set(full ${WORK}/kill_full.ftarc)
set(killed ${WORK}/kill_resumed.ftarc)
file(REMOVE ${full} ${killed})
# About 1000 runs, a second or two: the kill at 20 records falls early in it.
set(tune ${CLI} tune --strategy oracle --oracle-budget 1000 --theta-ref-deg 15 --payload-kg 0.3
  --json)

run(${tune} --no-archive)
set(reference "${last_out}")
run(${tune} --archive ${full})
json_field(distinct "${last_out}" oracle_runs)  # the runs an uninterrupted study needs
json_field(evaluations "${last_out}" oracle_evaluations)
foreach(field "gains;kvc" objective_oracle)  # the archive changes no answer
  json_field(want "${reference}" ${field})
  json_field(got "${last_out}" ${field})
  expect_equal("with an archive against without: ${field}" "${got}" "${want}")
endforeach()

run(${KILLER} ${killed} 20 ${tune} --archive ${killed})
run(${CLI} archive list --archive ${killed} --json)
json_field(saved "${last_out}" records)
json_field(corrupt "${last_out}" corrupt_records)
expect_equal("corrupt records after the kill" ${corrupt} 0)
if(saved LESS 20 OR NOT saved LESS distinct)
  message(FATAL_ERROR "${saved} records archived before the kill, of ${distinct}")
endif()

run(${tune} --archive ${killed})
set(resumed "${last_out}")
json_field(runs "${resumed}" oracle_runs)
json_field(hits "${resumed}" archive_hits)
json_field(asked "${resumed}" oracle_evaluations)
math(EXPR missing "${distinct} - ${saved}")
expect_equal("rerun: oracle runs (none of the ${saved} archived)" ${runs} ${missing})
math(EXPR answered "${evaluations} - ${missing}")
expect_equal("rerun: archive hits" ${hits} ${answered})
expect_equal("rerun: oracle evaluations" ${asked} ${evaluations})
foreach(field "gains;kvc" objective_oracle feasible stages termination)
  json_field(want "${reference}" ${field})
  json_field(got "${resumed}" ${field})
  expect_equal("rerun against the uninterrupted run: ${field}" "${got}" "${want}")
endforeach()

run(${tune} --archive ${killed})
json_field(runs "${last_out}" oracle_runs)
expect_equal("a third run: oracle runs" ${runs} 0)
