#!/bin/bash
# Mutation check of flextune's test suite: applies each patch of a mutations folder (one
# deliberate bug each, `git apply` from the repository root), rebuilds, runs the suite,
# records which tests failed, and reverts the patch. A mutation that no test catches is
# reported as SURVIVED.
#   usage: scripts/mutate.sh [repo (default: this checkout)] [mutations dir (default tests/mutations)]
#          env: BUILD (default <repo>/build), JOBS (default 2), TIMEOUT per test (default 120 s),
#               ONLY (a substring: run only the mutations whose file name contains it)
set -u
repo=${1:-$(cd "$(dirname "$0")/.." && pwd)}
mutations=${2:-$repo/tests/mutations}
build=${BUILD:-$repo/build}
jobs=${JOBS:-2}
timeout=${TIMEOUT:-120}
results=${RESULTS:-$build/mutations.md}
cd "$repo" || exit 1
if ! git diff --quiet -- lib apps; then
  echo "lib/ or apps/ has uncommitted changes: commit or stash them first" >&2
  exit 1
fi
echo "| mutation | file:line | tests that failed |" > "$results"
echo "|---|---|---|" >> "$results"
survivors=0
for patch in "$mutations"/*.patch; do
  name=$(basename "$patch" .patch)
  if [ -n "${ONLY:-}" ] && [[ "$name" != *"$ONLY"* ]]; then continue; fi
  file=$(sed -n 's|^+++ b/||p' "$patch" | head -1)
  line=$(sed -n 's/^@@ -[0-9,]* +\([0-9]*\).*/\1/p' "$patch" | head -1)
  # The changed line: the hunk's start plus the context lines before the first '+'.
  offset=$(awk '/^@@/{h=1;n=0;next} h&&/^\+/{print n;exit} h&&/^[ -]/{if($0 !~ /^-/)n++}' "$patch")
  where="$file:$((line + offset))"
  if ! git apply "$patch"; then
    echo "| $name | $where | PATCH DOES NOT APPLY |" >> "$results"
    continue
  fi
  echo "=== $name ($where)"
  if ! cmake --build "$build" -j"$jobs" > "$build/mutation-$name.build.log" 2>&1; then
    failed="(build failed, see $build/mutation-$name.build.log)"
  else
    ctest --test-dir "$build" -j"$jobs" --timeout "$timeout" > "$build/mutation-$name.ctest.log" 2>&1
    failed=$(sed -n '/The following tests FAILED:/,$p' "$build/mutation-$name.ctest.log" |
             sed -n 's/^[[:space:]]*[0-9]* - \([^ ]*\) .*/\1/p' | sort | tr '\n' ' ')
  fi
  git apply -R "$patch" || git checkout -- "$file"
  if [ -z "$failed" ]; then
    failed="SURVIVED (no test failed)"
    survivors=$((survivors + 1))
  fi
  echo "    failed: $failed"
  echo "| $name | $where | $failed |" >> "$results"
done
# Rebuild the unmutated tree so the build folder matches the sources again.
cmake --build "$build" -j"$jobs" > /dev/null 2>&1
cat "$results"
exit $survivors
