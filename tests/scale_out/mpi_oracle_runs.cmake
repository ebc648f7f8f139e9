# The farm of oracle runs (farm/mpi_run_farm.hpp) under mpirun --oversubscribe -np 3: sweep,
# tune (the learning loop's batches, a robust study's samples and verification set) and
# schedule give the threaded run's results exactly — every JSON field but the wall times,
# the thread count and the MPI counts; the schedule's CSV but its wall-time column — and
# --json reports 3 ranks and the runs each evaluated, summing to the command's oracle
# runs, ranks 1 and 2 among them where whole batches are asked for (workers are served
# first). -DCLI, -DMPIEXEC, -DWORKDIR,
# -DSTUDIES (tests/cli/data/studies).
file(REMOVE_RECURSE ${WORKDIR})
file(MAKE_DIRECTORY ${WORKDIR})
# Open MPI refuses root unless told; set for this test's processes only (CI runs as root).
set(mpirun ${CMAKE_COMMAND} -E env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    ${MPIEXEC} --oversubscribe -np 3)

include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
flextune_scaled_timeout(refusal_timeout_s 60)

# What may differ between two runs of one command: how long it took, on how many threads,
# and where the runs went.
function(stable_part var json)
  string(REGEX REPLACE "\"([a-z_]*wall_time_s|surrogate_build_time_s|speedup|threads)\":[^,}]*,?"
         "" s "${json}")
  string(REGEX REPLACE "\"runs_per_rank\":\\[[^]]*\\],?" "" s "${s}")
  string(REGEX REPLACE "\"ranks\":[0-9]+,?" "" s "${s}")
  set(${var} "${s}" PARENT_SCOPE)
endfunction()

# ranks = 3, three counts summing to `runs`; with "spread", ranks 1 and 2 each some (whole
# batches go to the workers first; single runs asked for one at a time may all be rank 0's).
function(check_counts what json runs)
  json_field(ranks "${json}" ranks)
  expect_equal("${what}: ranks" "${ranks}" 3)
  string(JSON n LENGTH "${json}" runs_per_rank)
  expect_equal("${what}: counts" "${n}" 3)
  set(sum 0)
  foreach(r 0 1 2)
    json_field(c "${json}" runs_per_rank ${r})
    math(EXPR sum "${sum} + ${c}")
    if(ARGV3 STREQUAL "spread" AND r GREATER 0 AND c EQUAL 0)
      message(FATAL_ERROR "${what}: rank ${r} evaluated nothing")
    endif()
  endforeach()
  expect_equal("${what}: runs over the ranks" "${sum}" "${runs}")
endfunction()

function(same_report what threaded mpi)
  stable_part(a "${threaded}")
  stable_part(b "${mpi}")
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "${what}: the MPI run's report differs from the threaded run's:\n${a}\n${b}")
  endif()
endfunction()

# A small network for the sweep's surrogate column (the oracle's is what is farmed).
run(${CLI} dataset --n 24 --seed 5 --threads 1 --out d.csv)
run(${CLI} train --data d.csv --out m.json --hidden 5 --restarts 1 --committee 1
    --test-fraction 0 --threads 1)

# The sweep: its 60 grid points in one batch.
set(sweep sweep --model m.json --points 60 --json --no-archive)
run(${CLI} ${sweep})
set(threaded "${last_out}")
run(${mpirun} ${CLI} ${sweep})
same_report(sweep "${threaded}" "${last_out}")
check_counts(sweep "${last_out}" 60 spread)

# The learning loop in batches of 4.
set(learn tune --strategy learn --learn-batch 4 --json --no-archive)
run(${CLI} ${learn})
set(threaded "${last_out}")
run(${mpirun} ${CLI} ${learn})
same_report(learn "${threaded}" "${last_out}")
json_field(runs "${last_out}" oracle_runs)
check_counts(learn "${last_out}" ${runs} spread)

# A robust study: samples, the worst-point search, the verification set and the curves.
set(robust tune --study ${STUDIES}/robust_oracle.json --json --no-archive)
run(${CLI} ${robust})
set(threaded "${last_out}")
run(${mpirun} ${CLI} ${robust})
same_report(robust "${threaded}" "${last_out}")
# Every run of the call: the robust tuning's, the nominal comparison's and the curves'.
json_field(runs "${last_out}" total_oracle_evaluations)
check_counts(robust "${last_out}" ${runs})

# A schedule over 2 grid points (oracle strategy).
set(schedule schedule --study ${STUDIES}/schedule_key.json --json --no-archive)
run(${CLI} ${schedule} --out threaded.json --csv threaded.csv)
set(threaded "${last_out}")
run(${mpirun} ${CLI} ${schedule} --out mpi.json --csv mpi.csv)
string(REPLACE "threaded." "mpi." threaded "${threaded}")
same_report(schedule "${threaded}" "${last_out}")
json_field(runs "${last_out}" oracle_evaluations)
check_counts(schedule "${last_out}" ${runs})
foreach(f threaded mpi)
  file(STRINGS ${WORKDIR}/${f}.csv rows)
  # The wall-time column (the one before the last) says how long a point took.
  list(TRANSFORM rows REPLACE ",[^,]*,([^,]*)$" ",\\1")
  set(${f}_rows "${rows}")
endforeach()
expect_equal("schedule CSV" "${mpi_rows}" "${threaded_rows}")

# A command that does not farm its runs: refused once, by rank 0, exit code 2.
execute_process(COMMAND ${mpirun} ${CLI} simulate --json WORKING_DIRECTORY ${WORKDIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT ${refusal_timeout_s})
message("simulate under mpirun: exit ${rc}\n${out}${err}")
if(NOT rc EQUAL 2 OR NOT err MATCHES "only 'dataset', 'sweep', 'tune' and 'schedule' run")
  message(FATAL_ERROR "simulate under mpirun: expected exit code 2 and the refusal")
endif()

# --version under mpirun: printed once (by rank 0), exit 0.
run(${mpirun} ${CLI} --version)
string(REGEX MATCHALL "flextune [0-9]" versions "${last_out}")
list(LENGTH versions version_count)
expect_equal("--version lines under mpirun" "${version_count}" 1)
