#!/usr/bin/env bash
# Builds bench_flatten if needed, runs it with repetitions and writes
# docs/results/performance-flatten.md (ratios of medians against OpenImageIO and OpenEXR, machine,
# date, command) and the plot docs/results/flatten-numeric-error.png (error and time of numeric
# mode against N).
#   bench/run_flatten.sh [BUILD_DIR]     default BUILD_DIR: build-bench beside this folder
# Environment: REPS (default 3), MIN_TIME seconds a repetition (default 0.2), FILTER (a
# --benchmark_filter regex, default all), OUT_DIR (default DOCS_DIR, else
# docs/results/; the page links the plot beside it). About 3 minutes on 2 cores.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
reps=${REPS:-3}
min_time=${MIN_TIME:-0.2}
filter=${FILTER:-.}
out_dir=${OUT_DIR:-${DOCS_DIR:-$root/docs/results}}

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target bench_flatten

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmd="$build/bin/bench_flatten --benchmark_repetitions=$reps --benchmark_min_time=$min_time"
cmd+=" --benchmark_report_aggregates_only=true --benchmark_filter=$filter --benchmark_format=json"
echo "running: $cmd" >&2
$cmd >"$tmp/bench.json"

# The plot needs matplotlib: Debian's python3-matplotlib serves /usr/bin/python3, which may not
# be the python3 first on PATH.
python=python3
for candidate in python3 /usr/bin/python3; do
  if command -v "$candidate" >/dev/null && "$candidate" -c "import matplotlib" 2>/dev/null; then
    python=$candidate
    break
  fi
done
mkdir -p "$out_dir"
"$python" "$here/flatten_report.py" "$tmp/bench.json" "$out_dir/performance-flatten.md" \
  "$out_dir/flatten-numeric-error.png" \
  "bench/run_flatten.sh  # = ${cmd#"$root/"}, REPS=$reps MIN_TIME=$min_time, on $(basename "$build")"
if [ -n "${KEEP_JSON:-}" ]; then cp "$tmp/bench.json" "$KEEP_JSON"; fi
echo "wrote $out_dir/performance-flatten.md and $out_dir/flatten-numeric-error.png" >&2
