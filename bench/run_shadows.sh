#!/usr/bin/env bash
# Shadow maps against shadow rays on samples/scenes/pbr_sweep.json (spot with a gobo and a
# directional light): render time and the flattened error against the ray-traced shadows, per
# map resolution and bias, in both visibility modes; writes docs/results/shadows.md (DOCS_DIR:
# there instead).
# Usage: bench/run_shadows.sh [BUILD_DIR] [WxH]   (defaults: build 200x112)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
res=${2:-200x112}
bin="$build/bin"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene="$here/../samples/scenes/pbr_sweep.json"
render() { # MODE NAME ARGS...: prints the render seconds
  local mode=$1 name=$2; shift 2
  "$bin/deeprender" "$scene" --resolution "$res" --mode "$mode" --ao off --threads 1 -o "$work/$name.exr" --force "$@" 2>&1 |
    sed -n 's/.* in \([0-9.]*\) s (.*/\1/p' | head -1
  "$bin/exrdeepflatten" "$work/$name.exr" -o "$work/$name.flat.exr" --no-depth --force
}
table="$work/table.md"
for mode in ray reyes; do
  t_ref=$(render $mode ref_$mode --shadows ray)
  echo "| $mode | shadow rays | - | $t_ref | 0 | 0 |" >> "$table"
  for size in 256 512 1024 2048; do
    for bias in 0.001 0.005 0.02; do
      t=$(render $mode map --shadows map --shadow-map-res $size --shadow-bias $bias)
      d=$(oiiotool "$work/ref_$mode.flat.exr" "$work/map.flat.exr" --diff 2>&1 || true)
      mean=$(sed -n 's/.*Mean error = \([0-9.e+-]*\).*/\1/p' <<< "$d")
      max=$(sed -n 's/.*Max error  = \([0-9.e+-]*\).*/\1/p' <<< "$d")
      echo "| $mode | map $size | $bias | $t | ${mean:-0} | ${max:-0} |" | tee -a "$table"
    done
  done
done
{
  echo "# Shadows: rays or maps"
  echo
  echo "\`deeprender --shadows ray\` (default) traces a shadow ray per light per shading point (Embree; the"
  echo "transmittance of translucent occluders multiplies). \`--shadows map\` looks up a shadow map per light"
  echo "(renderer/src/shadow_map.h: spot one perspective map over its cone, point a cube, directional an"
  echo "orthographic map over the scene's bounds; filled by casting a ray per texel from the light at shutter"
  echo "open; 2x2 percentage-closer filtering; \`--shadow-map-res\` texels a side, \`--shadow-bias\` a fraction of"
  echo "the distance to the light). Maps are opaque: translucent occluders cast full shadows."
  echo
  echo "Measured by \`bench/run_shadows.sh\` on samples/scenes/pbr_sweep.json at $res, AO off, one thread,"
  echo "$(date -u +%Y-%m-%d), load average $(cut -d' ' -f1 /proc/loadavg): render seconds as deeprender prints them"
  echo "(tiles only, the maps' build included), and the flattened RGBA error against the shadow-ray render"
  echo "of the same mode (oiiotool --diff: mean and max over pixels and channels)."
  echo
  echo "| mode | shadows | bias | seconds | mean error | max error |"
  echo "|---|---|---|---|---|---|"
  cat "$table"
  echo
} > "${DOCS_DIR:-$here/../docs/results}/shadows.md"
echo "wrote ${DOCS_DIR:-docs/results}/shadows.md"
