#!/usr/bin/env bash
# exrdeepholdout as a process: the baked holdout flattens like the deferred one (merge with the
# holdout marked matte), --flat, and clean failures.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepholdout"
W="$DATA/openexr-images/LowResLeftView_"

out=$("$tool" --help); check "--help shows an example" grep -q "Example:" <<< "$out"

# Two routes to the same picture: bake the Leaves' occlusion into the Balls, or merge the Balls
# with the Leaves marked matte; flatten both.
"$tool" "${W}Balls.exr" "${W}Leaves.exr" -o "$SCRATCH/held.exr"
"$BIN/exrdeepflatten" "$SCRATCH/held.exr" -o "$SCRATCH/held_flat.exr" --no-depth
"$BIN/exrdeepmerge" "${W}Balls.exr" --matte "${W}Leaves.exr" -o "$SCRATCH/deferred.exr"
"$BIN/exrdeepflatten" "$SCRATCH/deferred.exr" -o "$SCRATCH/deferred_flat.exr" --no-depth
check "baked and deferred holdouts agree (oiiotool --diff)" \
  oiiotool "$SCRATCH/held_flat.exr" "$SCRATCH/deferred_flat.exr" --fail 1e-5 --diff
check "the held-out image keeps no holdout samples" \
  bash -c "[ \$('$BIN/exrdeepinfo' --json '$SCRATCH/held.exr' | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())[\"matte\"])') = 0 ]"
# The holdout removes light: the held-out Balls have less alpha than the Balls.
"$BIN/exrdeepflatten" "${W}Balls.exr" -o "$SCRATCH/balls_flat.exr" --no-depth
sum() { oiiotool --stats "$1" | sed -n 's/.*Avg: *[^ ]* [^ ]* [^ ]* \([0-9.e-]*\).*/\1/p' | head -1; }
check "holding out lowers the mean alpha" python3 -c "import sys; sys.exit(0 if float('$(sum "$SCRATCH/held_flat.exr")') < float('$(sum "$SCRATCH/balls_flat.exr")') else 1)"

# The approximations (no cuts, samples scaled whole): on these files (points, few overlaps) they
# stay within 1e-3 of the deferred route (measured: 2.4e-4), keep the Balls' HALF channels and
# write no more samples than the exact holdout.
for method in average front; do
  "$tool" "${W}Balls.exr" "${W}Leaves.exr" -o "$SCRATCH/held_$method.exr" --method "$method"
  "$BIN/exrdeepflatten" "$SCRATCH/held_$method.exr" -o "$SCRATCH/held_${method}_flat.exr" --no-depth
  check "--method $method is near the deferred holdout (oiiotool --diff, 1e-3)" \
    oiiotool "$SCRATCH/held_${method}_flat.exr" "$SCRATCH/deferred_flat.exr" --fail 1e-3 --diff
  check "--method $method keeps HALF channels" \
    bash -c "'$BIN/exrdeepinfo' --json '$SCRATCH/held_$method.exr' | python3 -c 'import json,sys; c=json.loads(sys.stdin.readline())[\"channels\"]; sys.exit(0 if c[0][\"type\"] == \"half\" else 1)'"
done
samples() { "$BIN/exrdeepinfo" --json "$1" | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["samples"])'; }
check "--method average writes fewer bytes than the exact holdout" \
  bash -c "[ \$(stat -c %s '$SCRATCH/held_average.exr') -lt \$(stat -c %s '$SCRATCH/held.exr') ]"
check "--method front and average agree here (only points: nothing to average)" \
  bash -c "[ $(samples "$SCRATCH/held_front.exr") = $(samples "$SCRATCH/held_average.exr") ]"
check "an unknown --method is refused (usage error)" bash -c "! '$tool' '${W}Balls.exr' '${W}Leaves.exr' -o '$SCRATCH/x.exr' --method cut 2> '$SCRATCH/err.txt' && grep -q 'cut not in' '$SCRATCH/err.txt'"

"$tool" "${W}Balls.exr" "${W}Leaves.exr" -o "$SCRATCH/held.png" --flat
check "--flat writes a display image" grep -q "1024 x  576" <(oiiotool --info "$SCRATCH/held.png")

expect_error "refuses to overwrite without --force" "already exists" "$tool" "${W}Balls.exr" "${W}Leaves.exr" -o "$SCRATCH/held.exr"
cp "${W}Balls.exr" "$SCRATCH/in.exr"
expect_error "refuses to write over an input" "also an input" "$tool" "$SCRATCH/in.exr" "${W}Leaves.exr" -o "$SCRATCH/in.exr" --force
check "the input is untouched" cmp -s "${W}Balls.exr" "$SCRATCH/in.exr"
expect_error "missing holdout" "nope.exr" "$tool" "${W}Balls.exr" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr"
expect_error "damaged holdout" "NULL_pointer" "$tool" "${W}Balls.exr" "$DATA/damaged/NULL_pointer" -o "$SCRATCH/x.exr"
expect_error "a pixel over --max-pieces-per-pixel names the files and the pixel" \
  "LowResLeftView_Balls.exr held out by .*LowResLeftView_Leaves.exr: holdout: pixel ([0-9]*, [0-9]*): [0-9]* samples overlap" \
  "$tool" "${W}Balls.exr" "${W}Leaves.exr" -o "$SCRATCH/x.exr" --max-pieces-per-pixel 1
check "nothing left behind" bash -c "[ ! -e '$SCRATCH/x.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
finish
