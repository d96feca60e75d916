#!/usr/bin/env bash
# scripts/fuzz.sh SECONDS [HARNESS...]: builds the fuzz harnesses (clang-14, libFuzzer, ASan + UBSan, in
# build-fuzz/) and runs each for SECONDS (all of tests/fuzz/CMakeLists.txt's harnesses when none is named).
# Each run starts from the committed corpus (tests/fuzz/corpus/<harness>, read-only) and keeps what it finds in
# build-fuzz/fuzz/corpus/<harness>; crashes, leaks, timeouts and out-of-memory inputs go to
# build-fuzz/fuzz/findings/<harness>/. Prints per harness: executions, coverage (cov = edges, ft = features, from
# libFuzzer's final stats), and findings. Exit status 1 when anything was found.
#   FUZZ_JOBS=2 scripts/fuzz.sh 600    runs two harnesses at a time (FUZZ_NICE=19: at the lowest priority)
#   FUZZ_SKIP=ros2_msgs scripts/fuzz.sh 30   every harness but the named ones
# Needs the Debian packages clang-14 and libclang-rt-14-dev (scripts/setup.sh --fuzz; the normal GCC build does not).
set -euo pipefail

SECONDS_EACH=${1:?usage: scripts/fuzz.sh SECONDS [HARNESS...]}
shift
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
JOBS=${FUZZ_JOBS:-1}
NICE=${FUZZ_NICE:-10}   # 19 leaves the CPU to builds on a shared machine

for tool in clang-14 clang++-14; do
  command -v $tool >/dev/null || { echo "fuzz.sh: $tool not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
done

if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang-14 CXX=clang++-14 nice -n 10 cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DOBJREC_FUZZ=ON -DOBJREC_BUILD_TESTS=OFF -DOBJREC_BUILD_BENCHMARKS=OFF >/dev/null
fi
mapfile -t ALL < "$BUILD/tests/fuzz/harnesses.txt" 2>/dev/null || true
if [ ${#ALL[@]} -eq 0 ]; then
  nice -n 10 cmake "$BUILD" >/dev/null
  mapfile -t ALL < "$BUILD/tests/fuzz/harnesses.txt"
fi
HARNESSES=("$@")
[ ${#HARNESSES[@]} -eq 0 ] && HARNESSES=("${ALL[@]}")
HARNESSES=($(printf '%s\n' "${HARNESSES[@]}" | grep -v '^$'))
# FUZZ_SKIP="a b": harnesses left out (CI leaves out one whose open finding is in a dependency, README).
for skip in ${FUZZ_SKIP:-}; do HARNESSES=($(printf '%s\n' "${HARNESSES[@]}" | grep -vx "$skip")); done

nice -n 10 cmake --build "$BUILD" -j 2 --target $(printf 'objrec-fuzz-%s ' "${HARNESSES[@]}") >/dev/null

run_one() {
  local h=$1 work="$BUILD/fuzz/corpus/$1" found="$BUILD/fuzz/findings/$1" log="$BUILD/fuzz/logs/$1.log"
  mkdir -p "$work" "$found" "$(dirname "$log")"
  # -timeout: one input taking 10 s is a finding (a hang); -rss_limit_mb: so is one needing 2 GB.
  # -max_len 32 KiB: enough for every header and a few records; longer inputs only slow the search.
  ( cd "$found" && nice -n "$NICE" "$BUILD/tests/fuzz/objrec-fuzz-$h" -max_total_time="$SECONDS_EACH" -timeout=10 \
      -rss_limit_mb=2048 -max_len=32768 -print_final_stats=1 -artifact_prefix="$found/" \
      "$work" "$ROOT/tests/fuzz/corpus/$h" ) >"$log" 2>&1 || true
}

summary() {
  local h=$1 log="$BUILD/fuzz/logs/$1.log" found="$BUILD/fuzz/findings/$1"
  local execs cov ft findings
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  findings=$(find "$found" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  printf '%-18s %12s %7s %7s %9s\n' "$h" "${execs:-?}" "${cov:-?}" "${ft:-?}" "$findings"
  if [ "$findings" -gt 0 ]; then
    find "$found" -maxdepth 1 -type f | sed 's/^/    /'
    grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|fuzz invariant failed|terminate called' "$log" | sed 's/^/    /' || true
  fi
  [ "$findings" -eq 0 ]
}

echo "fuzz.sh: ${#HARNESSES[@]} harnesses, ${SECONDS_EACH} s each, $JOBS at a time (logs: $BUILD/fuzz/logs/)"
running=0
for h in "${HARNESSES[@]}"; do
  run_one "$h" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait

printf '%-18s %12s %7s %7s %9s\n' harness executions cov ft findings
status=0
for h in "${HARNESSES[@]}"; do summary "$h" || status=1; done
exit $status
