# mpirun --oversubscribe -np 3 flextune dataset against the threaded run: the same CSV and
# sidecar byte for byte, and --json reporting 3 ranks and the patterns each computed (every
# rank some, summing to n); failed evaluations recorded as such on any rank and retried on
# request. -DCLI, -DMPIEXEC, -DWORKDIR, -DARGS ('|'-separated recipe).
string(REPLACE "|" ";" args "${ARGS}")
file(REMOVE_RECURSE ${WORKDIR})
file(MAKE_DIRECTORY ${WORKDIR})
# Open MPI refuses root unless told; set here for this test's processes only (CI runs as
# root in a container).
set(mpirun ${CMAKE_COMMAND} -E env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    ${MPIEXEC} --oversubscribe -np 3)

include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
flextune_scaled_timeout(refusal_timeout_s 60)

run(${CLI} dataset ${args} --threads 1 --out threaded.csv)
run(${mpirun} ${CLI} dataset ${args} --out mpi.csv --json)
string(JSON ranks GET "${last_out}" ranks)
string(JSON n GET "${last_out}" n)
string(JSON counts LENGTH "${last_out}" patterns_per_rank)
if(NOT ranks EQUAL 3 OR NOT counts EQUAL 3)
  message(FATAL_ERROR "expected 3 ranks and 3 counts, got ${ranks} and ${counts}")
endif()
set(sum 0)
foreach(r 0 1 2)
  string(JSON c GET "${last_out}" patterns_per_rank ${r})
  math(EXPR sum "${sum} + ${c}")
  # Ranks 1 and 2 get a chunk each before rank 0's thread could take everything.
  if(r GREATER 0 AND c EQUAL 0)
    message(FATAL_ERROR "rank ${r} computed nothing")
  endif()
endforeach()
if(NOT sum EQUAL n)
  message(FATAL_ERROR "patterns_per_rank sums to ${sum}, not n = ${n}")
endif()
foreach(f .csv .csv.meta.json)
  same(threaded${f} mpi${f})
endforeach()

# A bad option under mpirun: refused once, by rank 0, with the documented exit code.
execute_process(COMMAND ${mpirun} ${CLI} dataset ${args} --shard 5/4 --out never.csv
  WORKING_DIRECTORY ${WORKDIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
  TIMEOUT ${refusal_timeout_s})
message("bad option under mpirun: exit ${rc}\n${out}${err}")
if(NOT rc EQUAL 2 OR NOT err MATCHES "--shard: shard 5/4: the part must be between 1 and 4")
  message(FATAL_ERROR "a bad option under mpirun: expected exit code 2 and the message")
endif()
string(REGEX MATCHALL "flextune: error" errors "${err}")
list(LENGTH errors error_count)
if(NOT error_count EQUAL 1)
  message(FATAL_ERROR "the error was printed ${error_count} times, not once (by rank 0)")
endif()

# Failed evaluations under mpirun (a 1 ns wall-clock limit: passed at the first check of
# every run, on whichever rank): every row failed; then a resume with --retry-failed under
# mpirun computes exactly those rows again and gives the threaded run's file.
run(${mpirun} ${CLI} dataset --n 30 --seed 4 --eval-time-limit-s 1e-9 --out failed.csv --json)
string(JSON failed GET "${last_out}" failed)
string(JSON unstable GET "${last_out}" unstable)
if(NOT failed EQUAL 30 OR NOT unstable EQUAL 0)
  message(FATAL_ERROR "expected 30 failed and 0 unstable rows, got ${failed} and ${unstable}")
endif()
file(STRINGS ${WORKDIR}/failed.csv reasons REGEX ",nan,0,[0-9]+,failed: wall-clock limit 1e-09 s")
list(LENGTH reasons reason_count)
if(NOT reason_count EQUAL 30)
  message(FATAL_ERROR "expected 30 rows 'nan,0,...,failed: wall-clock limit', got ${reason_count}")
endif()
run(${CLI} dataset --n 30 --seed 4 --threads 1 --out fresh.csv)
run(${mpirun} ${CLI} dataset --n 30 --seed 4 --retry-failed --out failed.csv --json)
string(JSON retried GET "${last_out}" retried_failed_rows)
string(JSON resumed GET "${last_out}" resumed)
if(NOT retried EQUAL 30 OR NOT resumed EQUAL 0)
  message(FATAL_ERROR "expected 30 rows retried and none resumed, got ${retried} and ${resumed}")
endif()
same(fresh.csv failed.csv)

# An MPMD launch (two command lines, 'a : b'): refused by rank 0 naming the ranks, exit 2,
# nothing written: a worker computes rows with its own options, so ranks running
# --law pd would fill an mpid file with pd rows (exit 0 before), and a dataset rank 0
# with sweep workers waited on them for ever.
set(mpmd ${CMAKE_COMMAND} -E env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    ${MPIEXEC} --oversubscribe)
foreach(other "dataset;${args};--law;pd;--out;mpmd.csv" "sweep")
  execute_process(COMMAND ${mpmd} -np 1 ${CLI} dataset ${args} --out mpmd.csv
                          : -np 2 ${CLI} ${other}
    WORKING_DIRECTORY ${WORKDIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
    TIMEOUT ${refusal_timeout_s})
  message("MPMD launch with '${other}': exit ${rc}\n${err}")
  if(NOT rc EQUAL 2 OR NOT err MATCHES
     "every rank runs rank 0.s flextune and command line; ranks 1, 2 run another command line")
    message(FATAL_ERROR "an MPMD launch: expected exit code 2 and the message naming ranks 1, 2")
  endif()
  if(EXISTS ${WORKDIR}/mpmd.csv)
    message(FATAL_ERROR "an MPMD launch wrote mpmd.csv")
  endif()
endforeach()
