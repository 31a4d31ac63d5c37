#!/usr/bin/env bash
# Runs each libFuzzer target for SECONDS (default 60), one after the other on one core, seeded
# with every file under the shared data folder (good and damaged), samples/*.exr and the kept
# crashers in tests/corpus/. Builds the fuzzers first (clang, ASan + UBSan) in BUILD_DIR
# (default build-fuzz/). The growing corpus stays in BUILD_DIR/fuzz-corpus/<fuzzer>/; a crash,
# leak, timeout or oversized allocation leaves its input in BUILD_DIR/fuzz-artifacts/ and makes
# the script fail. FUZZ_KEEP_GOING=1 runs in libFuzzer's fork mode (still one process at a time)
# and carries on after a finding, to collect several in one run. Not part of the default test
# command.
#   scripts/run-fuzzers.sh SECONDS [FUZZER...]      (FUZZER: fuzz_read_exr, fuzz_flatten_merge)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift || true
fuzzers=("$@")
[ ${#fuzzers[@]} -gt 0 ] || fuzzers=(fuzz_read_exr fuzz_flatten_merge)
build=${BUILD_DIR:-$here/build-fuzz}
data=${DEEP_SHARED_DATA:-$here/../shared/data}

if [ ! -f "$build/CMakeCache.txt" ]; then
  mkdir -p "$build"
  CC=clang CXX=clang++ cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DDEEP_BUILD_FUZZERS=ON -DDEEP_SANITIZE=address,undefined -DDEEP_BUILD_TESTS=OFF \
    -DDEEP_BUILD_TOOLS=OFF -DDEEP_BUILD_BENCH=OFF -DDEEP_BUILD_RENDERER=OFF -DDEEP_BUILD_SAMPLES=OFF > "$build/configure.log" 2>&1 ||
    { cat "$build/configure.log"; exit 1; }
fi
# FUZZ_NO_BUILD=1 runs the binaries as they are.
[ "${FUZZ_NO_BUILD:-0}" = 1 ] || cmake --build "$build" --parallel "${FUZZ_BUILD_JOBS:-2}" --target "${fuzzers[@]}"

# Seeds: links to the inputs (nothing copied), refreshed every run.
seeds="$build/fuzz-seeds"
rm -rf "$seeds" && mkdir -p "$seeds"
i=0
while IFS= read -r -d '' f; do
  ln -s "$f" "$seeds/$(printf '%04d' $i)_$(basename "$f")"
  i=$((i + 1))
done < <(find "$data" "$here/tests/corpus" -type f -print0 2>/dev/null
         find "$here/samples" -maxdepth 1 -name '*.exr' -print0)
echo "run-fuzzers: $i seed files"

scratch=$(mktemp -d /dev/shm/libdeep_fuzz.XXXXXX)
trap 'rm -rf "$scratch"' EXIT
status=0
for f in "${fuzzers[@]}"; do
  corpus="$build/fuzz-corpus/$f"
  artifacts="$build/fuzz-artifacts"
  mkdir -p "$corpus" "$artifacts"
  log="$build/fuzz-$f.log"
  echo "run-fuzzers: $f for $seconds s (log $log)"
  # -rss_limit_mb / -malloc_limit_mb: the fuzzers read with 256 MB limits (fuzz_support.cpp), so
  # any single allocation over 1 GB is one the limits failed to bound.
  keep=()
  [ "${FUZZ_KEEP_GOING:-0}" = 1 ] && keep=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
  # Slow-unit artifacts are not findings (the sanitizers slow every input down); hangs are
  # timeouts (-timeout).
  findings() { ls "$artifacts" | grep -cE "^$f-(crash|leak|oom|timeout)-" || true; }
  before=$(findings)
  rc=0
  DEEP_FUZZ_SCRATCH="$scratch" ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/bin/$f" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -max_len=1048576 -print_final_stats=1 "${keep[@]}" \
    -artifact_prefix="$artifacts/$f-" "$corpus" "$seeds" > "$log" 2>&1 || rc=$?
  after=$(findings)
  if [ "$rc" -ne 0 ] || [ "$after" -ne "$before" ]; then
    echo "run-fuzzers: $f FOUND $((after - before)) PROBLEM(S) (exit $rc), see $log and $artifacts/"
    tail -40 "$log"
    status=1
  fi
  grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)|^#[0-9]+.*DONE' "$log" || true
  echo "run-fuzzers: corpus $(ls "$corpus" | wc -l) inputs"
done
exit $status
