#!/usr/bin/env bash
# --quality draft|preview|final on deeprender, exrdeepflatten, exrdeepcollapse, exrdeepdefocus:
# every preset parses, stands for exactly the options it documents (bit-identical outputs),
# explicit options override it, final is today's default, and an unknown name is a one-line
# usage error.
source "$(dirname "$0")/lib.sh"
scene="$SOURCE/samples/scenes/everything.json"
r=("$BIN/deeprender" "$scene" --resolution 32x18 --quiet --force)
same() { cmp -s "$1" "$2"; }
differ() { ! cmp -s "$1" "$2"; }
# unknown_preset TOOL ARGS...: exit 2, the error on one line naming the option and the value,
# then only the usual "Run with --help" line.
unknown_preset() {
  local rc=0 err="$SCRATCH/unknown.txt"
  "$@" --quality ultra > /dev/null 2> "$err" || rc=$?
  [ "$rc" = 2 ] && [ "$(grep -c . "$err")" -le 2 ] && head -1 "$err" | grep -q -- "--quality" &&
    head -1 "$err" | grep -q "ultra" && { [ "$(grep -c . "$err")" = 1 ] || sed -n 2p "$err" | grep -q -- "--help"; }
}

# deeprender
"${r[@]}" -o "$SCRATCH/default.exr"
for q in draft preview final; do
  check "deeprender --quality $q parses and renders" "${r[@]}" --quality $q -o "$SCRATCH/r_$q.exr"
done
check "deeprender: final is today's default, bit for bit" same "$SCRATCH/r_final.exr" "$SCRATCH/default.exr"
"${r[@]}" -o "$SCRATCH/r_draft_explicit.exr" --samples 4 --ao-samples 1 --shadows map --shadow-map-res 256 \
  --volume-method march --volume-steps 8 --depth-tolerance 0.05
check "deeprender: draft is the options it documents" same "$SCRATCH/r_draft.exr" "$SCRATCH/r_draft_explicit.exr"
check "deeprender: draft is not the default" differ "$SCRATCH/r_draft.exr" "$SCRATCH/default.exr"
"${r[@]}" -o "$SCRATCH/r_preview_explicit.exr" --samples 16 --ao-samples 1
check "deeprender: preview is the options it documents" same "$SCRATCH/r_preview.exr" "$SCRATCH/r_preview_explicit.exr"
"${r[@]}" --quality draft --samples 16 --shadows ray -o "$SCRATCH/r_draft_over.exr"
"${r[@]}" -o "$SCRATCH/r_draft_over_explicit.exr" --samples 16 --ao-samples 1 --shadows ray \
  --volume-method march --volume-steps 8 --depth-tolerance 0.05
check "deeprender: explicit options override the preset" same "$SCRATCH/r_draft_over.exr" "$SCRATCH/r_draft_over_explicit.exr"
"${r[@]}" --quality draft --collapse exact -o "$SCRATCH/r_draft_exact.exr"
"${r[@]}" -o "$SCRATCH/r_draft_exact_explicit.exr" --samples 4 --ao-samples 1 --shadows map --shadow-map-res 256 \
  --volume-method march --volume-steps 8 --collapse exact
check "deeprender: --collapse exact keeps its zero tolerance under a preset" same "$SCRATCH/r_draft_exact.exr" "$SCRATCH/r_draft_exact_explicit.exr"
check "deeprender: unknown preset is a one-line usage error" unknown_preset "${r[@]}" -o "$SCRATCH/x.exr"
check "deeprender --help shows the presets and an example" bash -c "'$BIN/deeprender' --help | grep -q -- '--quality draft'"

# exrdeepflatten on the render
f=("$BIN/exrdeepflatten" "$SCRATCH/default.exr" --quiet --force)
"${f[@]}" -o "$SCRATCH/f_default.exr"
for q in draft preview final; do check "exrdeepflatten --quality $q parses" "${f[@]}" --quality $q -o "$SCRATCH/f_$q.exr"; done
"${f[@]}" --mode numeric --steps 1 -o "$SCRATCH/f_numeric1.exr"
check "exrdeepflatten: draft is numeric, 1 step" same "$SCRATCH/f_draft.exr" "$SCRATCH/f_numeric1.exr"
check "exrdeepflatten: draft differs from analytic" differ "$SCRATCH/f_draft.exr" "$SCRATCH/f_default.exr"
check "exrdeepflatten: final and preview are the default" bash -c "cmp -s '$SCRATCH/f_final.exr' '$SCRATCH/f_default.exr' && cmp -s '$SCRATCH/f_preview.exr' '$SCRATCH/f_default.exr'"
"${f[@]}" --quality draft --mode analytic -o "$SCRATCH/f_draft_analytic.exr"
check "exrdeepflatten: --mode overrides the preset" same "$SCRATCH/f_draft_analytic.exr" "$SCRATCH/f_default.exr"
"${f[@]}" --quality draft --steps 8 -o "$SCRATCH/f_draft8.exr"
"${f[@]}" --mode numeric --steps 8 -o "$SCRATCH/f_numeric8.exr"
check "exrdeepflatten: --steps overrides the preset" same "$SCRATCH/f_draft8.exr" "$SCRATCH/f_numeric8.exr"
check "exrdeepflatten: unknown preset is a one-line usage error" unknown_preset "${f[@]}" -o "$SCRATCH/x.exr"

# exrdeepcollapse on the render
c=("$BIN/exrdeepcollapse" "$SCRATCH/default.exr" --quiet --force)
"${c[@]}" -o "$SCRATCH/c_default.exr" > /dev/null
for q in draft preview final; do check "exrdeepcollapse --quality $q parses" bash -c "$(printf '%q ' "${c[@]}") --quality $q -o '$SCRATCH/c_$q.exr' > /dev/null"; done
"${c[@]}" --preset recommended --max-samples 4 -o "$SCRATCH/c_draft_explicit.exr" > /dev/null
check "exrdeepcollapse: draft is recommended with K 4" same "$SCRATCH/c_draft.exr" "$SCRATCH/c_draft_explicit.exr"
"${c[@]}" --preset recommended -o "$SCRATCH/c_recommended.exr" > /dev/null
check "exrdeepcollapse: preview is recommended" same "$SCRATCH/c_preview.exr" "$SCRATCH/c_recommended.exr"
check "exrdeepcollapse: final is the default (exact)" same "$SCRATCH/c_final.exr" "$SCRATCH/c_default.exr"
check "exrdeepcollapse: draft is not preview" differ "$SCRATCH/c_draft.exr" "$SCRATCH/c_preview.exr"
"${c[@]}" --quality draft --max-samples 8 -o "$SCRATCH/c_draft8.exr" > /dev/null
"${c[@]}" --preset recommended --max-samples 8 -o "$SCRATCH/c_rec8.exr" > /dev/null
check "exrdeepcollapse: --max-samples overrides the preset" same "$SCRATCH/c_draft8.exr" "$SCRATCH/c_rec8.exr"
"${c[@]}" --quality draft --preset exact -o "$SCRATCH/c_draft_exact.exr" > /dev/null
"${c[@]}" --preset exact --max-samples 4 -o "$SCRATCH/c_exact4.exr" > /dev/null
check "exrdeepcollapse: --preset overrides the preset's" same "$SCRATCH/c_draft_exact.exr" "$SCRATCH/c_exact4.exr"
check "exrdeepcollapse: unknown preset is a one-line usage error" unknown_preset "${c[@]}" -o "$SCRATCH/x.exr"

# exrdeepdefocus on the render
d=("$BIN/exrdeepdefocus" "$SCRATCH/default.exr" --quiet --force --focal-length 150 --fstop 1 --focus-distance 5)
"${d[@]}" -o "$SCRATCH/d_default.exr"
for q in draft preview final 1 2 4 8; do check "exrdeepdefocus --quality $q parses" "${d[@]}" --quality $q -o "$SCRATCH/d_$q.exr"; done
"${d[@]}" --method gather -o "$SCRATCH/d_gather.exr"
check "exrdeepdefocus: draft is the gather" same "$SCRATCH/d_draft.exr" "$SCRATCH/d_gather.exr"
check "exrdeepdefocus: preview is quality 2" same "$SCRATCH/d_preview.exr" "$SCRATCH/d_2.exr"
check "exrdeepdefocus: final is quality 8, the default" bash -c "cmp -s '$SCRATCH/d_final.exr' '$SCRATCH/d_default.exr' && cmp -s '$SCRATCH/d_8.exr' '$SCRATCH/d_default.exr'"
check "exrdeepdefocus: quality 2 is not 8" differ "$SCRATCH/d_2.exr" "$SCRATCH/d_8.exr"
"${d[@]}" --quality draft --method scatter -o "$SCRATCH/d_draft_scatter.exr"
check "exrdeepdefocus: --method overrides the preset" same "$SCRATCH/d_draft_scatter.exr" "$SCRATCH/d_2.exr"
check "exrdeepdefocus: unknown preset is a one-line usage error" unknown_preset "${d[@]}" -o "$SCRATCH/x.exr"
check "no output left by the usage errors" [ ! -e "$SCRATCH/x.exr" ]
finish
