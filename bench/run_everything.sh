#!/usr/bin/env bash
# samples/scenes/everything.json (and fog_spot.json for the volume figures) rendered deep in both
# modes with the default collapse (volume segments on one depth grid a pixel), without the grid
# (--no-volume-grid) and with the exact collapse; each deep file flattened by exrdeepflatten and
# compared per channel with the renderer's conventional render (--flat, ray mode). Prints a
# markdown table: render time, deep samples a pixel (volumetric in brackets), file size, and the
# mean / max absolute difference per channel (R, G, B, A) against --flat and against the same
# mode's exact-collapse flatten.
# Usage: bench/run_everything.sh [BUILD_DIR] [WxH] [SAMPLES]   (default build, 320x180, 64)
# Targets: deeprender exrdeepflatten exrdeepinfo; needs oiiotool. About 8 minutes on 2 cores.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
res=${2:-320x180}
spp=${3:-64}
bin=$build/bin
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Per channel "mean/max" of |A - B| over the pixels (oiiotool --diff on one channel at a time;
# it reports nothing when no pixel differs by more than 1e-6).
diffch() {
  local out="" c d mean max
  for c in R G B A; do
    d=$(oiiotool "$1" --ch "$c" "$2" --ch "$c" --diff 2>&1 || true)
    mean=$(sed -n 's/.*Mean error = *\([^ ]*\).*/\1/p' <<< "$d")
    max=$(sed -n 's/.*Max error *= *\([^ ]*\).*/\1/p' <<< "$d")
    if [ -z "$mean" ]; then out+="< 1e-6"; else out+=$(printf '%.2g / %.2g' "$mean" "$max"); fi
    [ "$c" = A ] || out+=", "
  done
  echo "$out"
}
samples() {
  "$bin/exrdeepinfo" --json "$1" | python3 -c "import json,sys; d=json.loads(sys.stdin.readline()); \
print('%.1f (%.1f)' % (d['mean_samples_per_pixel'], d['volumetric'] / d['pixels']))"
}

echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average $(cut -d' ' -f1 /proc/loadavg) at the start; $res, $spp camera samples a pixel"
for name in everything fog_spot; do
  scene=$here/samples/scenes/$name.json
  flat=$work/${name}_flat.exr
  "$bin/deeprender" "$scene" --resolution "$res" --samples "$spp" --flat "$flat" --force 2> "$work/log"
  flatTime=$(sed -n 's/.*rays in \([0-9.]*\) s.*/\1/p' "$work/log")
  echo
  echo "### $name.json ($res, $spp samples a pixel; --flat: $flatTime s)"
  echo
  echo "| mode | collapse | render (s) | samples/pixel (volumetric) | file (MB) | vs --flat: mean / max R, G, B, A | vs exact collapse: mean / max R, G, B, A |"
  echo "|---|---|---|---|---|---|---|"
  modes="ray reyes"
  [ "$name" = fog_spot ] && modes=ray # the volume figures: ray mode
  for mode in $modes; do
    for variant in exact default no-grid; do
      opts=()
      [ "$variant" = exact ] && opts=(--collapse exact)
      [ "$variant" = no-grid ] && opts=(--no-volume-grid)
      out=$work/${name}_${mode}_$variant.exr
      "$bin/deeprender" "$scene" --mode "$mode" --resolution "$res" --samples "$spp" -o "$out" \
        --force "${opts[@]}" 2> "$work/log"
      t=$(sed -n 's/.* in \([0-9.]*\) s (.*/\1/p' "$work/log")
      "$bin/exrdeepflatten" "$out" -o "$work/f_${mode}_$variant.exr" --no-depth --force
      size=$(python3 -c "import os,sys; print('%.2f' % (os.path.getsize(sys.argv[1]) / 1e6))" "$out")
      vsExact="-"
      [ "$variant" = exact ] || vsExact=$(diffch "$work/f_${mode}_$variant.exr" "$work/f_${mode}_exact.exr")
      echo "| $mode | $variant | $t | $(samples "$out") | $size | $(diffch "$work/f_${mode}_$variant.exr" "$flat") | $vsExact |"
      rm -f "$out"
    done
  done
done
