#!/usr/bin/env bash
# Runs a fixed set of tool runs (every tool, on the samples, the renderer's scenes and the real
# files in ../shared/data) with the tools in BIN, writes their outputs into OUT and prints one
# "sha1  name" line an output. Run it with the tools of two commits and compare the two lists
# (`diff`): a change that must not change behaviour leaves every line equal.
#   scripts/output-digests.sh build/bin /tmp/digests-after > after.txt
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BIN OUT" >&2; exit 2; }
bin=$(cd "$1" && pwd)
mkdir -p "$2"
out=$(cd "$2" && pwd)
here=$(cd "$(dirname "$0")/.." && pwd)
data=$(realpath "${DEEP_SHARED_DATA:-$here/../shared/data}") # one spelling of the path, whatever the clone
scenes=$here/samples/scenes
cd "$out"
rm -f ./*.exr ./*.png ./*.txt ./*.json
q=(--force --threads 2) # stderr is not a terminal here: no progress is drawn

run() { # NAME COMMAND...: runs the command; its stdout is kept as NAME.txt
  local name=$1; shift
  "$@" > "$name.txt" 2> "$name.err" || { echo "output-digests: $name failed:" >&2; cat "$name.err" >&2; exit 1; }
}

# The renderer (both modes, the main job's elements, crops, AOVs, flat reference).
run r_set "$bin/deeprender" "$scenes/comp_set.json" -o set.exr --aov id "${q[@]}"
run r_char "$bin/deeprender" "$scenes/comp_character.json" --mode reyes -o character.exr --aov id "${q[@]}"
run r_all_flat "$bin/deeprender" "$scenes/comp_all.json" --flat all_flat.exr "${q[@]}"
run r_isect "$bin/deeprender" "$scenes/intersection.json" -o isect.exr --resolution 80x45 --aov id,N,P "${q[@]}"
run r_isect_reyes "$bin/deeprender" "$scenes/intersection.json" --mode reyes -o isect_reyes.exr --resolution 80x45 "${q[@]}"
run r_crop "$bin/deeprender" "$scenes/comp_set.json" -o set_crop.exr --crop 10,10,90,60 "${q[@]}"
run r_every "$bin/deeprender" "$scenes/everything.json" -o every.exr --resolution 96x54 --samples 16 "${q[@]}"
run r_every_reyes "$bin/deeprender" "$scenes/everything.json" --mode reyes -o every_reyes.exr --resolution 96x54 --samples 16 "${q[@]}"

# The main job's compositing steps.
run e_matte "$bin/exrdeepedit" character.exr -o character_matte.exr --set-matte "${q[@]}"
run m_holdout "$bin/exrdeepmerge" set.exr character_matte.exr -o set_holdout.exr "${q[@]}"
run m_comp "$bin/exrdeepmerge" set.exr character.exr -o comp.exr "${q[@]}"
run m_comp_tidy "$bin/exrdeepmerge" set.exr character.exr -o comp_tidy.exr --tidy "${q[@]}"
run f_comp "$bin/exrdeepflatten" comp.exr -o comp.exr.flat.exr --filter gaussian "${q[@]}"
run f_comp_png "$bin/exrdeepflatten" comp.exr -o comp.png --filter gaussian "${q[@]}"
run d_comp "$bin/exrdeepdefocus" comp.exr -o comp_defocus.exr --focal-length 52.3 --filmback 36 --fstop 2 \
  --focus-distance 6.2 --scene-unit 0.1 "${q[@]}"
run d_comp_deep "$bin/exrdeepdefocus" comp.exr -o comp_defocus_deep.exr --deep --focal-length 52.3 --filmback 36 \
  --fstop 2 --focus-distance 6.2 --scene-unit 0.1 --quality 2 "${q[@]}"
run e_premult "$bin/exrdeepedit" comp.exr -o comp_coverage.exr --premult-coverage "${q[@]}"
run f_legacy "$bin/exrdeepflatten" comp_coverage.exr -o comp_legacy.exr --legacy "${q[@]}"
run h_holdout "$bin/exrdeepholdout" set.exr character.exr -o set_baked.exr "${q[@]}"
run h_holdout_flat "$bin/exrdeepholdout" set.exr character.exr -o set_baked_flat.exr --flat "${q[@]}"

# The other tools on real files.
weta=$data/openexr-images
run i_weta "$bin/exrdeepinfo" "$weta/LowResLeftView_Balls.exr" --json
run i_comp "$bin/exrdeepinfo" comp.exr --json
run m_weta "$bin/exrdeepmerge" "$weta/LowResLeftView_Balls.exr" "$weta/LowResLeftView_Leaves.exr" \
  "$weta/LowResLeftView_Trunks.exr" -o weta.exr "${q[@]}"
run f_weta "$bin/exrdeepflatten" weta.exr -o weta_flat.exr "${q[@]}"
run f_weta_num "$bin/exrdeepflatten" weta.exr -o weta_num.exr --mode numeric --filter mitchell "${q[@]}"
run f_dcx "$bin/exrdeepflatten" "$data/opendcx/dcx_random.exr" -o dcx_random_flat.exr "${q[@]}"
run c_weta "$bin/exrdeepcollapse" weta.exr -o weta_collapsed.exr --preset recommended "${q[@]}"
run c_set "$bin/exrdeepcollapse" set.exr -o set_collapsed.exr --max-samples 4 "${q[@]}"
run x_weta "$bin/exrdeeptransform" "$weta/LowResLeftView_Balls.exr" -o balls_rot.exr --rotate 7.5 "${q[@]}"
run x_set "$bin/exrdeeptransform" set.exr -o set_box.exr --scale 0.75 --filter box "${q[@]}"
run e_crop "$bin/exrdeepedit" comp.exr -o comp_crop.exr --crop 20,20,120,80 "${q[@]}"
run e_zrange "$bin/exrdeepedit" comp.exr -o comp_zrange.exr --zrange 2,8 "${q[@]}"
run e_matte_z "$bin/exrdeepedit" comp.exr -o comp_matte_z.exr --zrange 0,6 --outside --set-matte "${q[@]}"
run e_hard "$bin/exrdeepedit" "$data/openexr/objectid.deep.exr" -o objectid_hard.exr --set-hard-surface "${q[@]}"
run n_flat "$bin/exrdeepen" comp.exr.flat.exr -o comp_deepened.exr --z-channel Z "${q[@]}"
run rc_comp "$bin/exrdeeprecolor" comp.exr comp_defocus.exr -o comp_recolored.exr "${q[@]}"
run rc_comp_ta "$bin/exrdeeprecolor" comp.exr comp.exr.flat.exr -o comp_recolored_ta.exr --target-alpha "${q[@]}"

rm -f ./*.err
sha1sum -- *.exr *.png *.txt | sort -k2
