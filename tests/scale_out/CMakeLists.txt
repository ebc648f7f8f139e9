# Scale-out: job-array parts and their merge through the CLI; the MPI farm when built.
set(work ${CMAKE_CURRENT_BINARY_DIR})

# Bad --shard values: exit code 2, naming the option, the value and the rule.
flextune_add_cli_failure_test(so_shard_past_count unit
  "--shard: shard 3/2: the part must be between 1 and 2" dataset --n 10 --shard 3/2 --out never.csv)
flextune_add_cli_failure_test(so_shard_zero unit
  "--shard: shard 0/0: the number of parts must be >= 1" dataset --n 10 --shard 0/0 --out never.csv)
flextune_add_cli_failure_test(so_shard_text unit
  "--shard: 'two/4' is not a part i/n" dataset --n 10 --shard two/4 --out never.csv)
flextune_add_cli_failure_test(so_shard_more_than_n unit
  "--shard: shard 2/5: more parts than the 3 patterns" dataset --n 3 --shard 2/5 --out never.csv)
flextune_add_cli_failure_test(so_shard_adaptive unit
  "--shard 1/2: applies to lhs, sobol and random designs"
  dataset --n 40 --design adaptive --shard 1/2 --out never.csv)
flextune_add_cli_failure_test(so_merge_no_parts unit "parts is required" merge --out never.csv)

# A whole (unsharded) file, which merge refuses as a part; and a lone part, whose merge
# names the missing ones.
flextune_add_cli_test(so_whole_file integration "wrote .*so_whole.csv: 6 patterns"
  dataset --n 6 --out ${work}/so_whole.csv)
flextune_add_cli_test(so_lone_part integration "wrote .*so_part1.csv: 3 patterns"
  dataset --n 6 --shard 1/2 --out ${work}/so_part1.csv)
set_tests_properties(so_whole_file so_lone_part PROPERTIES FIXTURES_SETUP so_files)
flextune_add_cli_failure_test(so_merge_not_a_part integration
  "so_whole.csv: not a part of a sharded run: its sidecar records no 'shard'"
  merge --out ${work}/never.csv ${work}/so_part1.csv ${work}/so_whole.csv)
flextune_add_cli_failure_test(so_merge_missing integration
  "merge: shard 2/2 missing" merge --out ${work}/never.csv ${work}/so_part1.csv)
flextune_add_cli_failure_test(so_merge_overlap integration
  "so_part1.csv \\(shard 1/2\\): overlaps .*so_part1.csv \\(shard 1/2\\)"
  merge --out ${work}/never.csv ${work}/so_part1.csv ${work}/so_part1.csv)
set_tests_properties(so_merge_not_a_part so_merge_missing so_merge_overlap
  PROPERTIES FIXTURES_REQUIRED so_files)

# The job array on this machine (examples/cluster/local_array.sh), merged, equals the
# unsharded run (about 200 oracle runs).
add_test(NAME so_job_array
  COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI}
          -DSCRIPT=${PROJECT_SOURCE_DIR}/examples/cluster/local_array.sh
          -DWORKDIR=${work}/job_array -P ${CMAKE_CURRENT_SOURCE_DIR}/job_array.cmake)
set_tests_properties(so_job_array PROPERTIES LABELS integration TIMEOUT 300)

if(FLEXTUNE_WITH_MPI)
  # The farm's chunk bounds from the measured time per pattern (no MPI run).
  flextune_add_test(test_chunk_bound unit test_chunk_bound.cpp)
  target_link_libraries(test_chunk_bound PRIVATE flextune_mpi)
  # mpirun from the MPI that was found (Debian: /usr/bin/mpiexec of Open MPI).
  find_program(FLEXTUNE_MPIEXEC NAMES mpiexec mpirun HINTS ${MPIEXEC_EXECUTABLE} REQUIRED)
  # 3 ranks on this machine's 2 cores, oversubscribed: a few seconds.
  add_test(NAME so_mpi_identical
    COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} -DMPIEXEC=${FLEXTUNE_MPIEXEC}
            -DWORKDIR=${work}/mpi_identical "-DARGS=--n|150|--seed|9|--metrics"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi_identical.cmake)
  # Checkpoints every 0.2 s, and a run of about 6 s at 3 ranks on 2 cores (3000 runs at
  # N = 5, 2.7 ms each with dop853): the kill finds it going, after its first checkpoint,
  # with seconds to spare on a faster machine (at 1200 runs and N = 4 the dop853 run took
  # under a second).
  add_test(NAME so_mpi_kill_resume
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_kill_resume.sh ${FLEXTUNE_CLI}
            ${FLEXTUNE_MPIEXEC} ${work}/mpi_kill --n 3000 --seed 2 --modes 5
            --checkpoint-interval-s 0.2)
  # sweep, tune (learning loop, robust study) and schedule with their oracle runs farmed.
  add_test(NAME so_mpi_oracle_runs
    COMMAND ${CMAKE_COMMAND} -DCLI=${FLEXTUNE_CLI} -DMPIEXEC=${FLEXTUNE_MPIEXEC}
            -DWORKDIR=${work}/mpi_oracle_runs -DSTUDIES=${PROJECT_SOURCE_DIR}/tests/cli/data/studies
            -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi_oracle_runs.cmake)
  # A worker whose options differ from rank 0's stops the run, named (no CLI: an MPMD
  # launch is refused before; this is a plant file that differs between nodes).
  add_executable(test_mpi_recipe_check test_mpi_recipe_check.cpp)
  target_compile_options(test_mpi_recipe_check PRIVATE -Wall -Wextra)
  target_include_directories(test_mpi_recipe_check PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_mpi_recipe_check PRIVATE flextune_mpi)
  add_test(NAME so_mpi_recipe_check
    COMMAND ${CMAKE_COMMAND} -E env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
            ${FLEXTUNE_MPIEXEC} --oversubscribe -np 3 $<TARGET_FILE:test_mpi_recipe_check>)
  set_tests_properties(so_mpi_identical so_mpi_kill_resume so_mpi_oracle_runs so_mpi_recipe_check
    PROPERTIES LABELS "integration;mpi" TIMEOUT 300 RUN_SERIAL TRUE)
  set_tests_properties(so_mpi_kill_resume PROPERTIES PASS_REGULAR_EXPRESSION "PASS")
  if(FLEXTUNE_SANITIZE)
    # Open MPI keeps allocations from MPI_Init to exit, which LeakSanitizer reports as
    # leaks of every rank; address and undefined-behaviour checks stay on.
    set_tests_properties(so_mpi_identical so_mpi_kill_resume so_mpi_oracle_runs
      so_mpi_recipe_check PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
endif()
