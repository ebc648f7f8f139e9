#!/usr/bin/env bash
# A data set as a Slurm job array: task i of n computes part i/n of the design into its own
# file, and a job that depends on the whole array merges the parts into the file one
# unsharded run writes (docs/scale-out.md). Not run in CI; local_array.sh does the same on
# one machine, and CI runs that.
#
#   sbatch --array=1-16 examples/cluster/slurm_array.sh       # the parts (16 here)
#   sbatch --dependency=afterok:<array job id> --export=ALL,MERGE=1 examples/cluster/slurm_array.sh
#
# A task that fails or is preempted is resubmitted as it is (sbatch --array=<i> ...): its
# part resumes from its last checkpoint, recomputing none of its saved rows. Each task may
# itself be an MPI job (srun flextune dataset ... under --ntasks), which farms its part.
#SBATCH --job-name=flextune-dataset
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=flextune-%A_%a.log
set -euo pipefail

FLEXTUNE=${FLEXTUNE:-flextune}
PARTS=${PARTS:-16}        # must equal the array's size
OUT=${OUT:-dataset.csv}   # the whole file; part i is ${OUT%.csv}.part<i>of<n>.csv
# The recipe: identical for every task (merge refuses parts of different recipes).
DATASET_ARGS=(--n 20000 --design lhs --seed 1 --metrics)

part() { echo "${OUT%.csv}.part$1of${PARTS}.csv"; }

if [ "${MERGE:-0}" = 1 ]; then
  files=()
  for i in $(seq 1 "$PARTS"); do files+=("$(part "$i")"); done
  exec "$FLEXTUNE" merge --out "$OUT" "${files[@]}"
fi

i=${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=1-$PARTS}
exec "$FLEXTUNE" dataset "${DATASET_ARGS[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$i/$PARTS" --out "$(part "$i")"
