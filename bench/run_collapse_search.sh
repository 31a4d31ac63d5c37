#!/usr/bin/env bash
# The sample limit K's two searches side by side (CollapseSearch::Greedy and ::Queue, one run):
# time against samples a pixel (bench_collapse_scaling, volumes and points, K = 4) and the
# flattened error at each K on bench/run_collapse.sh's inputs (bench_collapse --search both).
# Prints markdown tables (docs/collapse.md, "The queue against the exact greedy").
#   bench/run_collapse_search.sh [BUILD_DIR]      default BUILD_DIR: build-bench beside this folder
# Then a generated frame of fog-like overlapping volumes (bench_collapse_frame, 240 a pixel, in a
# temporary file) read and collapsed with the recommended preset by each search (the queue with
# and without the volume bins), timed; with BAND=1920x64 also a band of the full-width frame.
# Environment: DENSE (the tolerant configurations' generated input, default 64x64: the greedy
# takes seconds a configuration there), FRAME (the fog frame's size, default 128x72: the greedy
# takes about 10 ms a pixel on it), MAX_SECONDS (the greedy's scaling stops past it, default 20),
# THREADS (default 0 = all cores), RESULTS (keep the raw JSON lines there), FILES (as
# run_collapse.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
dense=${DENSE:-64x64}
maxs=${MAX_SECONDS:-20}
frame=${FRAME:-128x72}
threads=${THREADS:-0}

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target bench_collapse bench_collapse_scaling bench_collapse_frame >&2
data=$(sed -n 's/^DEEP_SHARED_DATA:PATH=//p' "$build/CMakeCache.txt")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
results=${RESULTS:-$tmp/results.jsonl}
: >"$results"

echo "### Time against samples a pixel (one thread, K = 4)"
for kind in volumes points; do
  echo
  "$build/bin/bench_collapse_scaling" --kind "$kind" --search both --max-seconds "$maxs"
done

bench="$build/bin/bench_collapse --threads $threads --search both --ks 1,2,4,8,16"
tolerant="z0.01rel a0.01,z0.01rel a0.01 c0.01,z0.05rel a0.05,id,z0.1abs,id z2.0abs n45"
files=${FILES:-exrflatten/sample1.exr openexr-images/LowResLeftView_Leaves.exr oiio/testsuite_oiiotool-deep_src_deepalpha.exr opendcx/dcx_random.exr}
{
  $bench --dense "$dense" --configs "$tolerant"
  $bench --dense 32x32 --configs exact
  # shellcheck disable=SC2046
  $bench $(for f in $files; do echo "$data/$f"; done)
} >>"$results"
echo
/usr/bin/python3 "$here/collapse_search_report.py" "$results"
echo
echo "### A generated fog frame, $frame, recommended preset (threads $threads)"
echo
"$build/bin/bench_collapse_frame" --write "$tmp/fog.exr" --size "$frame" --threads "$threads"
"$build/bin/bench_collapse_frame" --read "$tmp/fog.exr" --threads "$threads" --without-bins yes
rm -f "$tmp/fog.exr"
if [ -n "${BAND:-}" ]; then
  # A band of rows of the full frame (1920xROWS; 1920x64 is 29.5 M samples, 1.2 GB in memory),
  # queue with the bins only, written under BAND_DIR (default build/).
  banddir=${BAND_DIR:-$build}
  echo
  echo "### A band of the fog frame, $BAND, recommended preset, queue (threads $threads)"
  echo
  "$build/bin/bench_collapse_frame" --write "$banddir/fog-band.exr" --size "$BAND" --threads "$threads"
  "$build/bin/bench_collapse_frame" --read "$banddir/fog-band.exr" --search queue --threads "$threads"
  rm -f "$banddir/fog-band.exr"
fi
