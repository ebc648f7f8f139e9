#!/usr/bin/env bash
# The figures of docs/scale-out.md: a 2000-pattern data set at P = 1 (one thread), 2 and 3
# ranks, each repeated; then the simulated cluster (each oracle run a sleep of the measured
# oracle time) at 64 ranks. Prints one JSON line per run (benchmarks/scale_out.cpp), with
# the machine's load before each.
#   bash benchmarks/scale_out.sh [build folder] [repeats]
set -euo pipefail
build=${1:-build}
repeats=${2:-3}
bench=$build/benchmarks/scale_out
mpirun=(mpirun --oversubscribe)
# Open MPI refuses root unless told (containers); for these runs only.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

nproc_=$(nproc)
echo "# $(uname -srm), $nproc_ cores, $(date -u +%FT%TZ)"
for r in $(seq 1 "$repeats"); do
  echo "# load: $(cut -d' ' -f1-3 /proc/loadavg)"
  "$bench" --n 2000
  for p in 2 3; do
    echo "# load: $(cut -d' ' -f1-3 /proc/loadavg)"
    "${mpirun[@]}" -np "$p" "$bench" --n 2000
  done
  echo "# load: $(cut -d' ' -f1-3 /proc/loadavg)"
  "${mpirun[@]}" -np 2 "$bench" --n 2000 --rank0-schedules-only
done
# Simulated cluster: the oracle's time per run from the P = 1 run above is passed in by
# hand (SLEEP_MS, default 1.5 ms); 64 ranks of sleeping workers on this machine.
sleep_ms=${SLEEP_MS:-1.5}
for p in 8 64; do
  echo "# simulated, load: $(cut -d' ' -f1-3 /proc/loadavg)"
  "${mpirun[@]}" -np "$p" "$bench" --n $((p * 200)) --sleep-ms "$sleep_ms"
done
