#!/usr/bin/env bash
# A worker rank killed (SIGKILL) mid-run ends the MPI job; the rerun resumes from rank 0's
# last checkpoint: every saved row kept (resumed = rows saved), none of them recomputed
# (computed = n - rows saved), and the final file equals the threaded run's byte for byte.
# The kill comes once a checkpoint exists (polled for), and the verdict is on file contents
# and counts only.
#   mpi_kill_resume.sh <flextune> <mpiexec> <workdir> <dataset options...>
set -euo pipefail
cli=$1 mpiexec=$2 work=$3
shift 3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
# For these processes only (CI runs as root).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fail() { echo "FAIL: $*" >&2; exit 1; }

"$cli" dataset "$@" --threads 2 --out threaded.csv >/dev/null

"$mpiexec" --oversubscribe -np 3 "$cli" dataset "$@" --out mpi.csv >mpirun1.log 2>&1 &
launcher=$!
# The first checkpoint (the CSV is written only by a checkpoint): at most 60 s.
for _ in $(seq 1 600); do
  [ -f mpi.csv ] && break
  kill -0 "$launcher" 2>/dev/null || break
  sleep 0.1
done
[ -f mpi.csv ] || fail "no checkpoint appeared"
victim=""
for pid in $(pgrep -P "$launcher" || true); do
  if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1'; then
    victim=$pid
  fi
done
[ -n "$victim" ] || fail "rank 1 not found among the launcher's children (did the run end already?)"
kill -KILL "$victim"
if wait "$launcher"; then fail "the job went on after a rank was killed"; fi

cp mpi.csv saved.csv
saved=$(($(wc -l <saved.csv) - 1))
n=$(($(wc -l <threaded.csv) - 1))
echo "killed rank 1 (pid $victim); $saved of $n rows saved"
[ "$saved" -lt "$n" ] || fail "the run had finished before the kill (make it longer)"

"$mpiexec" --oversubscribe -np 3 "$cli" dataset "$@" --out mpi.csv --json >rerun.json 2>rerun.err ||
  { cat rerun.err >&2; fail "the rerun failed"; }
cat rerun.json
grep -q "\"resumed\":$saved," rerun.json || fail "resumed is not the $saved rows saved"
grep -q "\"computed\":$((n - saved))," rerun.json || fail "computed is not the $((n - saved)) rows missing"
cmp mpi.csv threaded.csv || fail "the resumed file differs from the threaded run's"
cmp mpi.csv.meta.json threaded.csv.meta.json || fail "the sidecars differ"
# Every saved row is in the final file as it was.
[ -z "$(comm -23 <(sort saved.csv) <(sort mpi.csv))" ] || fail "a saved row changed"
echo "PASS"
