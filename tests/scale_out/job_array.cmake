# examples/cluster/local_array.sh (the Slurm array on one machine) against the unsharded
# run: the merged CSV and sidecar must equal the whole run's, byte for byte. Then a part is
# deleted and the script rerun: the other parts resume with nothing to compute, and the
# merge is the same again. -DCLI, -DSCRIPT, -DWORKDIR.
set(args --n 37 --seed 4 --design sobol)
file(REMOVE_RECURSE ${WORKDIR})
file(MAKE_DIRECTORY ${WORKDIR})

include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)

run(${CLI} dataset ${args} --threads 2 --out whole.csv)
run(${CMAKE_COMMAND} -E env FLEXTUNE=${CLI} JOBS=2 bash ${SCRIPT} 4 merged.csv ${args})
if(NOT last_out MATCHES "wrote merged.csv: 37 patterns .* from 4 parts")
  message(FATAL_ERROR "the merge did not report 37 patterns from 4 parts")
endif()
same(whole.csv merged.csv)
same(whole.csv.meta.json merged.csv.meta.json)

# A lost part (its files deleted): the rerun computes it alone, the merge is unchanged.
file(REMOVE ${WORKDIR}/merged.part3of4.csv ${WORKDIR}/merged.part3of4.csv.meta.json)
run(${CMAKE_COMMAND} -E env FLEXTUNE=${CLI} JOBS=2 bash ${SCRIPT} 4 merged.csv ${args})
same(whole.csv merged.csv)
run(${CLI} dataset ${args} --shard 1/4 --out merged.part1of4.csv --json)
if(NOT last_out MATCHES "\"computed\":0,")
  message(FATAL_ERROR "a finished part was computed again")
endif()
