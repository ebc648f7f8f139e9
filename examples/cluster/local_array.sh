#!/usr/bin/env bash
# slurm_array.sh on one machine: parts 1..n of a data set as background processes (at most
# JOBS at a time, one thread each), then the merge into the file an unsharded run writes.
#
#   examples/cluster/local_array.sh <parts> <whole.csv> [dataset options...]
#   e.g. FLEXTUNE=build/bin/flextune examples/cluster/local_array.sh 4 d.csv --n 2000 --seed 1
#
# Part i goes to <whole>.part<i>of<n>.csv. A part that failed is simply rerun by running
# the script again: finished parts resume with nothing to compute, the rest from their last
# checkpoint. Exit code: the first failing part's, else the merge's.
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 <parts> <whole.csv> [dataset options...]" >&2
  exit 2
fi
FLEXTUNE=${FLEXTUNE:-flextune}
JOBS=${JOBS:-$(nproc)}
parts=$1
out=$2
shift 2

part() { echo "${out%.csv}.part$1of${parts}.csv"; }

# In batches of JOBS, each part's exit code collected by its own wait.
status=0
i=1
while [ "$i" -le "$parts" ]; do
  pids=()
  for _ in $(seq 1 "$JOBS"); do
    [ "$i" -le "$parts" ] || break
    "$FLEXTUNE" dataset "$@" --threads 1 --shard "$i/$parts" --out "$(part "$i")" >/dev/null &
    pids+=($!)
    i=$((i + 1))
  done
  for p in "${pids[@]}"; do
    wait "$p" || { rc=$?; [ "$status" -ne 0 ] || status=$rc; }
  done
done
if [ "$status" -ne 0 ]; then
  echo "$0: a part failed (exit code $status); run the script again to resume it" >&2
  exit "$status"
fi

files=()
for i in $(seq 1 "$parts"); do files+=("$(part "$i")"); done
"$FLEXTUNE" merge --out "$out" "${files[@]}"
