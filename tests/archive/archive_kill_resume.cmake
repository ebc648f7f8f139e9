# The issue's restart goal: a tune killed with SIGKILL mid-run, then rerun, runs none of
# what the first run had finished (oracle runs = the uninterrupted run's minus the K runs
# archived before the kill) and gives the uninterrupted answer, bit for bit. STRATEGY is
# oracle (the archive's issue) or learn (issue 11: the learning loop's path depends only on
# the runs' results and its seed, so the rerun asks for the same points and the archive
# answers the ones it holds). The kill comes when the archive holds K records
# (kill_when_archived polls it), so the verdict is on what was archived, not on when the
# kill fell. Should the run end before K records are seen (a run far faster than the
# kill's poll, or the poller starved of the CPU), it is tried once more on a slower
# problem (5 modes); the test never passes without a kill mid-run.
#   cmake -DCLI=flextune -DKILLER=kill_when_archived -DWORK=dir [-DSTRATEGY=oracle|learn]
#         -P archive_kill_resume.cmake
set(STEP_TIMEOUT_S 240)
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
if(NOT DEFINED STRATEGY)
  set(STRATEGY oracle)
endif()
set(full ${WORK}/kill_${STRATEGY}_full.ftarc)
set(killed ${WORK}/kill_${STRATEGY}_resumed.ftarc)
file(REMOVE ${full} ${killed})
# The fields compared with the uninterrupted run (a path into the JSON, "." between keys).
set(compared gains objective_oracle feasible stages termination)
if(STRATEGY STREQUAL "oracle")
  # About 1000 runs, a second or two: the kill at 20 records falls early in it.
  set(tune ${CLI} tune --strategy oracle --theta-ref-deg 15 --payload-kg 0.3 --oracle-budget 1000
    --json)
  set(kill_at 20)
elseif(STRATEGY STREQUAL "learn")
  # Two gains under two requirements, a study: 6 initial runs archived as one batch, then
  # one run per iteration after the committees' fits (measured: 17 runs of the loop and the
  # report's metrics run, 3-6 s in all at load 6-12): the kill at 8 records falls in the
  # infill with some ten iterations to go.
  set(study ${WORK}/kill_learn_study.json)
  function(write_study modes)
    file(WRITE ${study} "{
  \"task\": {\"theta_ref_deg\": 15, \"payload_kg\": 0.3},
  \"gains\": {\"kp\": {\"min\": 300, \"max\": 800}, \"kvc\": {\"min\": 0, \"max\": 1e6}},
  \"requirements\": {\"settling_time_s\": 3.0, \"overshoot_percent\": 1.0},
  \"modes\": ${modes},
  \"strategy\": \"learn\"
}
")
  endfunction()
  write_study(2)
  set(tune ${CLI} tune --study ${study} --json)
  set(kill_at 8)
  list(APPEND compared learn.stop learn.iterations)
else()
  message(FATAL_ERROR "STRATEGY=${STRATEGY}: oracle or learn")
endif()

foreach(attempt 1 2)
  file(REMOVE ${killed})
  set(killer ${KILLER} ${killed} ${kill_at} ${tune} --archive ${killed})
  execute_process(COMMAND ${killer} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    TIMEOUT ${STEP_TIMEOUT_S})
  message("${killer}\nexit: ${rc}\nstdout: ${out}\nstderr: ${err}")
  if(rc EQUAL 0)
    break()
  endif()
  if(NOT rc EQUAL 1 OR attempt EQUAL 2)
    message(FATAL_ERROR "no kill mid-run (exit ${rc}): ${killer}")
  endif()
  message("the run ended before ${kill_at} records were seen: once more, with 5 modes")
  if(STRATEGY STREQUAL "oracle")
    list(APPEND tune --modes 5)
  else()
    write_study(5)
  endif()
endforeach()
run(${CLI} archive list --archive ${killed} --json)
json_field(saved "${last_out}" records)
json_field(corrupt "${last_out}" corrupt_records)
expect_equal("corrupt records after the kill" ${corrupt} 0)

# The uninterrupted run, without an archive and with a fresh one.
run(${tune} --no-archive)
set(reference "${last_out}")
run(${tune} --archive ${full})
json_field(distinct "${last_out}" oracle_runs)  # the runs an uninterrupted study needs
json_field(evaluations "${last_out}" oracle_evaluations)
foreach(field gains objective_oracle)  # the archive changes no answer
  json_field(want "${reference}" ${field})
  json_field(got "${last_out}" ${field})
  expect_equal("with an archive against without: ${field}" "${got}" "${want}")
endforeach()
if(STRATEGY STREQUAL "learn")
  # The loop never asks for a point twice: every evaluation is a run.
  expect_equal("learn: oracle runs of an uninterrupted run" ${distinct} ${evaluations})
endif()
if(saved LESS kill_at OR NOT saved LESS distinct)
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
if(STRATEGY STREQUAL "learn")
  expect_equal("learn rerun: archive hits against the records the kill left" ${hits} ${saved})
endif()
expect_equal("rerun: oracle evaluations" ${asked} ${evaluations})
foreach(field ${compared})
  string(REPLACE "." ";" path ${field})
  json_field(want "${reference}" ${path})
  json_field(got "${resumed}" ${path})
  expect_equal("rerun against the uninterrupted run: ${field}" "${got}" "${want}")
endforeach()

run(${tune} --archive ${killed})
json_field(runs "${last_out}" oracle_runs)
expect_equal("a third run: oracle runs" ${runs} 0)
