#!/usr/bin/env bash
# The main job, from a clean clone: installs what is missing, builds, renders the two elements of
# the default sample scene (samples/scenes/comp_set_fog.json: floor, wall and a crate in a haze lit
# by the sky and a gobo spot, ray traced; comp_character_lit.json: a motion-blurred ball in front
# of the crate and a translucent disk, as micropolygons) as deep EXRs with subpixel masks and
# volumetric samples, holds the set out by the character, merges, flattens, defocuses, and checks
# the flattened composite against one render of the whole scene and the defocused one against a
# thin-lens render of it. Writes into out/:
#   set.exr, character.exr      the rendered elements (deep, masks, flags, id channel)
#   set_holdout.png             the set cut out by the character (character marked matte, merged)
#   comp.exr, comp.png          both elements merged; flattened with a Gaussian filter
#   comp_defocus.png            the merge through a thin lens focused on the ball (deep defocus:
#                               the crate shows through the blurred edges of the disk, the haze
#                               blurs by its own depth)
#   comp_reference.png          the whole scene rendered at once, conventionally (the truth)
#   comp_defocus_reference.png  the whole scene rendered at once through the same thin lens
#   legacy_vs_masks.png         OpenEXR 2.0 flatten | subpixel-mask flatten of the same merge,
#                               labelled, their errors against the reference (|flatten - reference|
#                               x 10), and 8x close-ups where the ball meets the crate
# It prints both flattens' errors against the reference and the defocus's against the thin-lens
# render (mean, max, pixels off by more than 0.05).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
now() { date +%s%N; }
t0=$(now)
step() { printf '%-52s' "$1"; }
took() { local ms=$(( ($(now) - $1) / 1000000 )); printf '%4d.%01d s\n' $((ms / 1000)) $(((ms % 1000) / 100)); }

step "install dependencies"; s=$(now); scripts/install-deps.sh > out.install.log 2>&1 || { cat out.install.log; exit 1; }; took "$s"
# Only what the job runs (the tests and benchmarks build with scripts/run-tests.sh, in the same folder).
step "build (Release: the renderer and five tools)"; s=$(now)
BUILD_DIR="$here/build" BUILD_TARGET="deeprender exrdeepedit exrdeepmerge exrdeepflatten exrdeepdefocus deeptools_oiio" \
  scripts/build.sh > out.build.log 2>&1 || { tail -50 out.build.log; exit 1; }; took "$s"
rm -f out.install.log out.build.log
bin="$here/build/bin"
scenes=samples/scenes
mkdir -p out
quiet=()
[ -t 2 ] || quiet=(--quiet)

step "render the set in haze (ray mode, 64 samples a pixel)"; s=$(now)
"$bin/deeprender" $scenes/comp_set_fog.json -o out/set.exr --aov id --force "${quiet[@]}"; took "$s"
step "render the character (micropolygons, motion blur)"; s=$(now)
"$bin/deeprender" $scenes/comp_character_lit.json --mode reyes -o out/character.exr --aov id --force "${quiet[@]}"; took "$s"
step "hold the set out by the character"; s=$(now)
"$bin/exrdeepedit" out/character.exr -o out/character_matte.exr --set-matte --force
"$bin/exrdeepmerge" out/set.exr out/character_matte.exr -o out/set_holdout.exr --force
"$bin/exrdeepflatten" out/set_holdout.exr -o out/set_holdout.png --filter gaussian --force; took "$s"
step "merge the elements, flatten (Gaussian)"; s=$(now)
"$bin/exrdeepmerge" out/set.exr out/character.exr -o out/comp.exr --force
"$bin/exrdeepflatten" out/comp.exr -o out/comp.png --filter gaussian --force; took "$s"
step "deep defocus (f/2, focus on the ball)"; s=$(now)
# The camera's 38 degree view is a 52.3 mm lens on a 36 mm filmback; scene units of 10 cm make
# the set a miniature, so f/2 gives a visible depth of field.
# comp_all_fog_lens.json is comp_all_fog.json with that lens: aperture radius 52.3 / (2 x 2) mm,
# 0.13075 units, focused at 6.2 units.
"$bin/exrdeepdefocus" out/comp.exr -o out/.comp_defocus.exr --focal-length 52.3 --filmback 36 --fstop 2 \
  --focus-distance 6.2 --scene-unit 0.1 --force "${quiet[@]}" > /dev/null
oiiotool out/.comp_defocus.exr --ch R,G,B,A -o out/comp_defocus.png; took "$s"
step "reference: the whole scene through that lens"; s=$(now)
"$bin/deeprender" $scenes/comp_all_fog_lens.json --flat out/.comp_defocus_reference.exr --force "${quiet[@]}"
oiiotool out/.comp_defocus_reference.exr --ch R,G,B,A -o out/comp_defocus_reference.png
dof_diff=$(oiiotool out/.comp_defocus.exr --ch R,G,B,A out/.comp_defocus_reference.exr --ch R,G,B,A --fail 0.05 --diff 2>&1 || true)
took "$s"
step "reference: the whole scene in one render"; s=$(now)
"$bin/deeprender" $scenes/comp_all_fog.json --flat out/comp_reference.exr --force --quiet
"$bin/exrdeepflatten" out/comp.exr -o out/.comp_box.exr --no-depth --force
oiiotool out/comp_reference.exr -o out/comp_reference.png
diff=$(oiiotool out/.comp_box.exr --ch R,G,B,A out/comp_reference.exr --ch R,G,B,A --diff 2>&1 || true); took "$s"
step "legacy vs subpixel-mask flatten (box)"; s=$(now)
"$bin/exrdeepedit" out/comp.exr -o out/.comp_coverage.exr --premult-coverage --force
"$bin/exrdeepflatten" out/.comp_coverage.exr -o out/comp_legacy.png --legacy --force
"$bin/exrdeepflatten" out/.comp_coverage.exr -o out/.comp_legacy.exr --legacy --no-depth --force
"$bin/exrdeepflatten" out/comp.exr -o out/.comp_box.png --force
# Both flattens against the reference, and their error maps (|flatten - reference| x 10).
off=0.05 gain=10
legacy_diff=$(oiiotool out/.comp_legacy.exr --ch R,G,B,A out/comp_reference.exr --ch R,G,B,A --fail $off --diff 2>&1 || true)
masks_diff=$(oiiotool out/.comp_box.exr --ch R,G,B,A out/comp_reference.exr --ch R,G,B,A --fail $off --diff 2>&1 || true)
oiiotool out/.comp_legacy.exr --ch R,G,B out/comp_reference.exr --ch R,G,B --absdiff --mulc $gain -o out/.legacy_err.png
oiiotool out/.comp_box.exr --ch R,G,B out/comp_reference.exr --ch R,G,B --absdiff --mulc $gain -o out/.masks_err.png
# Close-ups as wide as the frames above them (48x64 pixels where the ball meets the crate, 8.3x,
# unfiltered), each panel labelled when the DejaVu font (scripts/install-deps.sh) is there.
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
label() { # IMAGE TEXT [COLOUR]
  [ -f "$font" ] || return 0
  oiiotool "$1" --text:x=10:y=26:size=18:color=${3:-0,0,0,1}:font="$font" "$2" -o "$1"
}
oiiotool out/comp_legacy.png --cut 48x64+118+72 --resample 400x533 -o out/.legacy_zoom.png
oiiotool out/.comp_box.png --cut 48x64+118+72 --resample 400x533 -o out/.masks_zoom.png
cp out/comp_legacy.png out/.legacy_frame.png
label out/.legacy_frame.png "OpenEXR 2.0 flatten (no masks)"
cp out/.comp_box.png out/.masks_frame.png
label out/.masks_frame.png "subpixel-mask flatten"
oiiotool out/.legacy_frame.png out/.masks_frame.png --mosaic:pad=8 2x1 -o out/.top.png
label out/.legacy_err.png "no masks: |flatten - reference| x $gain" 1,1,1,1
label out/.masks_err.png "masks: |flatten - reference| x $gain" 1,1,1,1
oiiotool out/.legacy_err.png out/.masks_err.png --mosaic:pad=8 2x1 -o out/.middle.png
oiiotool out/.legacy_zoom.png out/.masks_zoom.png --mosaic:pad=8 2x1 -o out/.bottom.png
# The frames, their error maps and the close-ups on a white sheet, 8 pixels apart (a 1x3 mosaic
# would pad every row to the close-ups' height).
height() { oiiotool --info "$1" | sed -E 's/.*: +[0-9]+ x +([0-9]+),.*/\1/'; }
top_h=$(height out/.top.png) mid_h=$(height out/.middle.png)
wide=$(oiiotool --info out/.top.png | sed -E 's/.*: +([0-9]+) x .*/\1/')
tall=$(( top_h + 8 + mid_h + 8 + $(height out/.bottom.png) ))
oiiotool out/.top.png --pattern constant:color=1,1,1,1 "${wide}x${tall}" 4 --paste +0+0 \
  out/.middle.png --swap --paste "+0+$(( top_h + 8 ))" \
  out/.bottom.png --swap --paste "+0+$(( top_h + 8 + mid_h + 8 ))" -o out/legacy_vs_masks.png
rm -f out/.legacy_zoom.png out/.masks_zoom.png out/.legacy_frame.png out/.masks_frame.png out/.top.png out/.bottom.png out/.comp_box.png out/.comp_box.exr \
      out/.comp_coverage.exr out/character_matte.exr out/set_holdout.exr out/.comp_legacy.exr out/.legacy_err.png out/.comp_defocus.exr out/.comp_defocus_reference.exr \
      out/.masks_err.png out/.middle.png
took "$s"

echo
echo "Merged elements against the one-render reference (box filter, linear):"
grep -E "Mean error|Max error" <<< "$diff" | sed 's/^ */  /'
# "mean / max / pixels off by more than $off" from an oiiotool --diff report.
errors() {
  local mean max over
  mean=$(sed -n 's/.*Mean error = *\([^ ]*\).*/\1/p' <<< "$1" | head -1)
  max=$(sed -n 's/.*Max error *= *\([^ ]*\).*/\1/p' <<< "$1" | head -1)
  over=$(sed -n "s/^ *\([0-9]*\) pixels .* over $off\$/\1/p" <<< "$1" | head -1)
  printf 'mean %s, max %s, %s pixels off by more than %s' "$mean" "$max" "${over:-0}" "$off"
}
echo
echo "Flattened merge (box) against the one-render reference, legacy vs masks (maps x $gain in legacy_vs_masks.png):"
printf '  %-38s %s\n' "OpenEXR 2.0 flatten (no masks):" "$(errors "$legacy_diff")"
printf '  %-38s %s\n' "subpixel-mask flatten:" "$(errors "$masks_diff")"
echo
echo "Deep defocus of the merge against the whole scene rendered through the same lens (64 lens samples"
echo "a pixel: the reference has sampling noise of its own, measured in docs/defocus.md):"
printf '  %-38s %s\n' "deep defocus:" "$(errors "$dof_diff")"
echo
echo "Outputs in $here/out:"
for f in out/set.exr out/character.exr out/set_holdout.png out/comp.exr out/comp.png out/comp_defocus.png out/comp_reference.png out/comp_defocus_reference.png \
         out/legacy_vs_masks.png; do
  printf '  %-32s %s\n' "$f" "$(du -h "$f" | cut -f1)"
done
printf '%-52s' "main job done in"; took "$t0"
