#!/usr/bin/env bash
# Builds the I/O benchmarks if needed, runs them with repetitions and writes
# docs/results/performance-io.md (ratios of medians, machine, date, command, peak memory).
#   bench/run_io.sh [BUILD_DIR]         default BUILD_DIR: build-bench beside this folder
# Environment: REPS (default 5), MIN_TIME seconds a repetition (default 0.3), FILTER (a
# --benchmark_filter regex, default all), OUT (default DOCS_DIR/performance-io.md, DOCS_DIR
# default docs/results). The raw JSON stays in BUILD_DIR/bench_io_results (render again:
# bench/io_report.py, see its usage). GEN=0: without the generated frame.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
reps=${REPS:-5}
min_time=${MIN_TIME:-0.3}
filter=${FILTER:-.}
out=${OUT:-${DOCS_DIR:-$root/docs/results}/performance-io.md}

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target bench_io bench_io_memory bench_stream

# A generated frame beside the third-party files: 512x288, Poisson 16 samples a pixel, half of
# them overlapping volumes, ZIPS (bench_stream --make; never committed). GEN=0 leaves it out.
if [ "${GEN:-1}" != 0 ]; then
  gen="$build/bench_io_frames/gen512x288x16.exr"
  mkdir -p "$(dirname "$gen")"
  [ -f "$gen" ] || "$build/bin/bench_stream" --make "$gen" 512 288 16 1 >/dev/null
  export DEEP_BENCH_IO_FILES="$gen"
fi

# The raw results stay in the build folder: io_report.py can render them again.
tmp="$build/bench_io_results"
mkdir -p "$tmp"
cmd="$build/bin/bench_io --benchmark_repetitions=$reps --benchmark_min_time=$min_time"
cmd+=" --benchmark_report_aggregates_only=true --benchmark_filter=$filter"
echo "running: $cmd" >&2
$cmd --benchmark_out="$tmp/bench.json" --benchmark_out_format=json

data=$(sed -n 's/^DEEP_SHARED_DATA:PATH=//p' "$build/CMakeCache.txt")
: >"$tmp/memory.jsonl"
for f in openexr-images/LeftView_Trunks.exr openexr-images/LowResLeftView_Leaves.exr \
         exrflatten/sample1.exr oiio/testsuite_oiiotool-deep_src_deepalpha.exr; do
  [ -f "$data/$f" ] || continue
  for reader in libdeep openexr oiio; do
    "$build/bin/bench_io_memory" "$reader" "$data/$f" >>"$tmp/memory.jsonl"
  done
done

mkdir -p "$(dirname "$out")"
python3 "$here/io_report.py" "$tmp/bench.json" "$tmp/memory.jsonl" "$out" \
  "${GLIBC_TUNABLES:+GLIBC_TUNABLES=$GLIBC_TUNABLES }bench/run_io.sh  # = $cmd, REPS=$reps MIN_TIME=$min_time, on $(basename "$build")" \
  "$here/io_notes.md"
