#!/usr/bin/env bash
# Validates the deep defocus against the renderer's own thin-lens depth of field and writes the
# measurements section of docs/defocus.md and its figures (docs/results/defocus-*.png).
#   bench/run_defocus.sh [BUILD_DIR]          default BUILD_DIR: build-bench beside this folder
# Renders samples/scenes/defocus_*.json with deeprender: the pinhole deep image (the input), and
# as ground truth the conventional thin-lens render (--flat) at 4x the resolution, box-averaged
# to 320 x 180 (1024 lens samples a pixel), twice with two seeds to measure its own noise; then
# bench_defocus compares the deep defocus at every quality level and a 2D depth-sliced defocus
# of the flattened image with it. Then the same with fog (samples/scenes/defocus_fog_*.json: a lit
# haze with gobo spots in front of and behind the focus plane; 160 x 90, ground truth at 2x: 256
# lens samples a pixel), on two inputs against the same truths: the default render (label fog)
# and one with the media cut at the depths 1.25^k (deeprender --volume-depth-ratio 0.25, label
# fog_cuts). Environment: THREADS (default 1: CPU times comparable across machines), OUT (default
# docs/defocus.md), PNG_DIR (the figures, default docs/results; OUT links them relative to
# itself), RESULTS (keep the raw JSON lines there), PARTS (default "surface fog": which
# validations to run; the page's section of a part not run is left as it is), FOG_INPUTS (more fog
# inputs, scored after the two above with bench_defocus --runs short (the quality 8 scatter and
# the unsliced defocus): space-separated LABEL:FLAGS, FLAGS the deeprender options with commas
# for spaces, e.g. FOG_INPUTS="fog_nogrid:--no-volume-grid fog_ct:--color-tolerance,0.01").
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
parts=${PARTS:-surface fog}
render="$build/bin/deeprender --quiet --force"
set -x
if [[ " $parts " == *" surface "* ]]; then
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
fi
if [[ " $parts " == *" fog "* ]]; then
$render "$scenes/defocus_fog_pinhole.json" -o "$tmp/fog_pinhole.exr" --aov id
# The same input with the media cut at the depths 1.25^k, as for an element rendered for defocus.
$render "$scenes/defocus_fog_pinhole.json" -o "$tmp/fog_cuts_pinhole.exr" --aov id --volume-depth-ratio 0.25
$render "$scenes/defocus_fog_pinhole.json" --flat "$tmp/fog_pinhole_2x.exr" --resolution 320x180
$render "$scenes/defocus_fog_lens.json" --flat "$tmp/fog_2x.exr" --resolution 320x180
$render "$scenes/defocus_fog_lens.json" --flat "$tmp/fog_2x_seed1.exr" --resolution 320x180 --seed 1
"$build/bin/bench_defocus" --label fog --scene "$scenes/defocus_fog_lens.json" --pinhole "$tmp/fog_pinhole.exr" \
  --truth "$tmp/fog_2x.exr" --truth2 "$tmp/fog_2x_seed1.exr" --pinhole-truth "$tmp/fog_pinhole_2x.exr" \
  --truth-scale 2 --band fog --threads "$threads" --png-dir "$png_dir" --crop 10,10,60,40 >>"$results"
"$build/bin/bench_defocus" --label fog_cuts --scene "$scenes/defocus_fog_lens.json" --pinhole "$tmp/fog_cuts_pinhole.exr" \
  --truth "$tmp/fog_2x.exr" --truth2 "$tmp/fog_2x_seed1.exr" --pinhole-truth "$tmp/fog_pinhole_2x.exr" \
  --truth-scale 2 --band fog --threads "$threads" --png-dir "$png_dir" --crop 10,10,60,40 >>"$results"
for input in ${FOG_INPUTS:-}; do
  label=${input%%:*}
  flags=${input#*:}
  # shellcheck disable=SC2086 # the flags are words
  $render "$scenes/defocus_fog_pinhole.json" -o "$tmp/${label}_pinhole.exr" --aov id ${flags//,/ }
  "$build/bin/bench_defocus" --label "$label" --scene "$scenes/defocus_fog_lens.json" --pinhole "$tmp/${label}_pinhole.exr" \
    --truth "$tmp/fog_2x.exr" --truth2 "$tmp/fog_2x_seed1.exr" --pinhole-truth "$tmp/fog_pinhole_2x.exr" \
    --truth-scale 2 --band fog --threads "$threads" --runs short --render-flags "${flags//,/ }" >>"$results"
done
fi
set +x
# The page's command names PARTS when it was given (a part not run keeps its section).
parts_env=""
if [ -n "${PARTS:-}" ]; then
  if [[ "$PARTS" == *" "* ]]; then parts_env="PARTS=\"$PARTS\" "; else parts_env="PARTS=$PARTS "; fi
fi
if [ -n "${FOG_INPUTS:-}" ]; then parts_env="${parts_env}FOG_INPUTS=\"$FOG_INPUTS\" "; fi
/usr/bin/python3 "$here/defocus_report.py" "$results" "$out" "THREADS=$threads ${parts_env}bench/run_defocus.sh $(basename "$build")" \
  "$png_dir"
