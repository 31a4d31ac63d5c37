#!/usr/bin/env bash
# The main job, from a clean clone: installs what is missing, builds, and composites the sample
# scene. Until the renderer lands the scene is samples/intersection.exr (two opaque discs crossing
# in depth over a card, every sample with an 8x8 subpixel mask). It writes into out/:
#   intersection.png            the subpixel-mask flatten (Gaussian filter)
#   intersection_legacy.png     what an OpenEXR 2.0 pipeline gets: coverage baked into alpha,
#                               masks and flags ignored (box filter)
#   legacy_vs_masks.png         legacy | masks (both box), with an 8x close-up of the crossing
#   intersection_coverage.exr   the deep file with coverage premultiplied (the legacy input)
#   intersection_info.json      exrdeepinfo's report on the deep file
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
now() { date +%s%N; }
t0=$(now)
step() { printf '%-46s' "$1"; }
took() { local ms=$(( ($(now) - $1) / 1000000 )); printf '%4d.%01d s\n' $((ms / 1000)) $(((ms % 1000) / 100)); }

step "install dependencies"; s=$(now); scripts/install-deps.sh > out.install.log 2>&1 || { cat out.install.log; exit 1; }; took "$s"
step "build (Release)"; s=$(now); BUILD_DIR="$here/build" scripts/build.sh > out.build.log 2>&1 || { tail -50 out.build.log; exit 1; }; took "$s"
rm -f out.install.log out.build.log
bin="$here/build/bin"
mkdir -p out
scene=samples/intersection.exr

step "describe the deep file"; s=$(now)
"$bin/exrdeepinfo" --json "$scene" > out/intersection_info.json; took "$s"
step "flatten with subpixel masks (Gaussian)"; s=$(now)
"$bin/exrdeepflatten" "$scene" -o out/intersection.png --filter gaussian --force; took "$s"
step "legacy vs subpixel-mask flatten (box)"; s=$(now)
# Legacy: what an OpenEXR 2.0 pipeline sees, coverage baked into alpha, masks and flags ignored.
"$bin/exrdeepedit" "$scene" -o out/intersection_coverage.exr --premult-coverage --force
"$bin/exrdeepflatten" out/intersection_coverage.exr -o out/intersection_legacy.png --legacy --force
"$bin/exrdeepflatten" "$scene" -o out/.masks_box.png --force
took "$s"
step "side-by-side comparison"; s=$(now)
# Top: legacy | masks; bottom: an 8x close-up of the line where the discs cross.
oiiotool out/intersection_legacy.png --cut 24x24+70+50 --resample 192x192 -o out/.legacy_zoom.png
oiiotool out/.masks_box.png --cut 24x24+70+50 --resample 192x192 -o out/.masks_zoom.png
oiiotool out/intersection_legacy.png out/.masks_box.png --mosaic:pad=8 2x1 -o out/.top.png
oiiotool out/.legacy_zoom.png out/.masks_zoom.png --mosaic:pad=8 2x1 -o out/.bottom.png
oiiotool out/.top.png out/.bottom.png --mosaic:pad=8 1x2 -o out/legacy_vs_masks.png
rm -f out/.legacy_zoom.png out/.masks_zoom.png out/.top.png out/.bottom.png out/.masks_box.png
took "$s"

echo
echo "Outputs in $here/out:"
for f in out/intersection.png out/intersection_legacy.png out/legacy_vs_masks.png out/intersection_info.json; do
  printf '  %-32s %s\n' "$f" "$(du -h "$f" | cut -f1)"
done
printf '%-46s' "main job done in"; took "$t0"
