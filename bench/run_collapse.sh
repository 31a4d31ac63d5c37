#!/usr/bin/env bash
# Measures sample collapsing's size / speed / accuracy trade and writes the measurements section
# of docs/collapse.md and the plot docs/results/collapse.png.
#   bench/run_collapse.sh [BUILD_DIR]         default BUILD_DIR: build-bench beside this folder
# Environment: DENSE (generated input size, default 256x256), FILES (shared files to measure,
# relative to ../shared/data, space-separated; default four), THREADS (default 0 = all cores),
# REPS (timing repetitions, best of, default 1), OUT (default docs/collapse.md), PLOT (default
# docs/results/collapse.png), DOCS_DIR (both there instead, side by side), RESULTS (where the raw
# JSON lines are kept, default a temporary file; the committed ones are
# docs/results/collapse-results.jsonl; `python3 bench/collapse_report.py RESULTS OUT PLOT COMMAND`
# redoes the page from them).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
dense=${DENSE:-256x256}
threads=${THREADS:-0}
reps=${REPS:-1}
out=${OUT:-${DOCS_DIR:-$root/docs}/collapse.md}
plot=${PLOT:-${DOCS_DIR:-$root/docs/results}/collapse.png}

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target bench_collapse
data=$(sed -n 's/^DEEP_SHARED_DATA:PATH=//p' "$build/CMakeCache.txt")
bench="$build/bin/bench_collapse --threads $threads --reps $reps"
tolerant="z0.01rel a0.01,z0.01rel a0.01 c0.01,z0.05rel a0.05,id,z0.1abs,id z2.0abs n45"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
results=${RESULTS:-$tmp/results.jsonl}
: >"$results"
set -x
# The dense input: every tolerance with every K; exact clustering without a limit.
$bench --dense "$dense" --configs "$tolerant" >>"$results"
$bench --dense "$dense" --configs exact --ks 0 >>"$results"
# Exact clustering under a limit leaves ~200 clusters a pixel to merge greedily: measured on a
# small dense input (it costs milliseconds a pixel).
$bench --dense 32x32 --configs exact >>"$results"
# Files written by other software.
files=${FILES:-exrflatten/sample1.exr openexr-images/LowResLeftView_Leaves.exr oiio/testsuite_oiiotool-deep_src_deepalpha.exr opendcx/dcx_random.exr}
# shellcheck disable=SC2046
$bench $(for f in $files; do echo "$data/$f"; done) >>"$results"
set +x
py=python3 # the first Python with matplotlib (a pyenv shim may not have the Debian packages)
"$py" -c "import matplotlib" 2>/dev/null || py=/usr/bin/python3
"$py" "$here/collapse_report.py" "$results" "$out" "$plot" \
  "DENSE=$dense THREADS=$threads REPS=$reps bench/run_collapse.sh $(basename "$build")"
