#!/usr/bin/env bash
# Validates the deep defocus against the renderer's own thin-lens depth of field and writes the
# measurements section of docs/defocus.md and its figures (docs/results/defocus-*.png).
#   bench/run_defocus.sh [BUILD_DIR]          default BUILD_DIR: build-bench beside this folder
# Renders samples/scenes/defocus_*.json with deeprender: the pinhole deep image (the input), and
# as ground truth the conventional thin-lens render (--flat) at 4x the resolution, box-averaged
# to 320 x 180 (1024 lens samples a pixel), twice with two seeds to measure its own noise; then
# bench_defocus compares the deep defocus at every quality level and a 2D depth-sliced defocus
# of the flattened image with it. Environment: THREADS (default 1: CPU times comparable across
# machines), OUT (default docs/defocus.md), PNG_DIR (the figures, default docs/results; OUT links
# them relative to itself), RESULTS (keep the raw JSON lines there).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
threads=${THREADS:-1}
out=${OUT:-$root/docs/defocus.md}
png_dir=${PNG_DIR:-$root/docs/results}
scenes=$root/samples/scenes

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target deeprender bench_defocus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
results=${RESULTS:-$tmp/results.jsonl}
: >"$results"
render="$build/bin/deeprender --quiet --force"
set -x
$render "$scenes/defocus_pinhole.json" -o "$tmp/pinhole.exr" --aov id
$render "$scenes/defocus_pinhole.json" --flat "$tmp/pinhole_4x.exr" --resolution 1280x720
for f in far near; do
  $render "$scenes/defocus_focus_$f.json" --flat "$tmp/${f}_4x.exr" --resolution 1280x720
  $render "$scenes/defocus_focus_$f.json" --flat "$tmp/${f}_4x_seed1.exr" --resolution 1280x720 --seed 1
done
# Edge crops: the card's right edge and the disk (far focus), the card's left edge (near focus).
"$build/bin/bench_defocus" --label far --scene "$scenes/defocus_focus_far.json" --pinhole "$tmp/pinhole.exr" \
  --truth "$tmp/far_4x.exr" --truth2 "$tmp/far_4x_seed1.exr" --pinhole-truth "$tmp/pinhole_4x.exr" \
  --fg-depth 3 --threads "$threads" --png-dir "$png_dir" --crop 150,45,100,60 >>"$results"
"$build/bin/bench_defocus" --label near --scene "$scenes/defocus_focus_near.json" --pinhole "$tmp/pinhole.exr" \
  --truth "$tmp/near_4x.exr" --truth2 "$tmp/near_4x_seed1.exr" --pinhole-truth "$tmp/pinhole_4x.exr" \
  --fg-depth 3 --threads "$threads" --png-dir "$png_dir" --crop 60,40,100,60 >>"$results"
set +x
/usr/bin/python3 "$here/defocus_report.py" "$results" "$out" "THREADS=$threads bench/run_defocus.sh $(basename "$build")" \
  "$png_dir"
