#!/usr/bin/env bash
# deeprender as a process: help, a render in each mode checked with exrdeepinfo and oiiotool,
# a farm split (crops merged by exrdeepmerge give the whole frame's file), determinism across
# thread counts, the flat reference against the deep preview, and every way it must refuse.
source "$(dirname "$0")/lib.sh"
tool="$BIN/deeprender"
scene="$SOURCE/samples/scenes/intersection.json"
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help lists --crop" grep -q -- "--crop" <<< "$out"
check "--version" "$tool" --version

# One render a mode: masks present, a preview PNG oiiotool can read, a summary line.
for mode in ray reyes; do
  err=$("$tool" "$scene" --resolution 96x54 --mode $mode -o "$SCRATCH/$mode.exr" --preview "$SCRATCH/$mode.png" 2>&1 >/dev/null)
  echo "$err"
  check "$mode: summary names the output" grep -q "$SCRATCH/$mode.exr: [0-9]* deep samples" <<< "$err"
  check "$mode: file has masks" [ "$(info "$SCRATCH/$mode.exr" has_masks)" = True ]
  check "$mode: preview is a 96x54 image" grep -q "96 x   54" <<< "$(oiiotool --info "$SCRATCH/$mode.png")"
done
check "--quiet prints nothing" [ -z "$("$tool" "$scene" --resolution 32x18 -o "$SCRATCH/q.exr" --quiet 2>&1)" ]

# A farm job: four crops merged equal the whole frame, byte for byte.
"$tool" "$scene" --resolution 96x54 -o "$SCRATCH/full.exr" --quiet
i=0
for crop in 0,0,47,26 48,0,95,26 0,27,47,53 48,27,95,53; do
  "$tool" "$scene" --resolution 96x54 --crop $crop -o "$SCRATCH/tile$i.exr" --quiet
  i=$((i + 1))
done
check "crop: data window is the crop" grep -q "(48 27) - (95 53)" <<< "$("$BIN/exrdeepinfo" "$SCRATCH/tile3.exr")"
"$BIN/exrdeepmerge" "$SCRATCH"/tile[0-3].exr -o "$SCRATCH/merged.exr"
check "merged crops == whole frame (file bytes)" cmp "$SCRATCH/full.exr" "$SCRATCH/merged.exr"

# Determinism: one thread or two, small tiles or large, same bytes.
"$tool" "$scene" --resolution 96x54 --threads 1 --tile-size 7 -o "$SCRATCH/t1.exr" --quiet
check "threads and tiles do not change the output" cmp "$SCRATCH/full.exr" "$SCRATCH/t1.exr"
"$tool" "$scene" --resolution 96x54 --seed 5 -o "$SCRATCH/seed5.exr" --quiet
check "the seed changes the jitter" bash -c "! cmp -s '$SCRATCH/full.exr' '$SCRATCH/seed5.exr'"

# The conventional render equals the flattened deep render (exact collapse) to float rounding.
"$tool" "$scene" --resolution 96x54 --collapse exact -o "$SCRATCH/exact.exr" --flat "$SCRATCH/flat.exr" --quiet
"$BIN/exrdeepflatten" "$SCRATCH/exact.exr" -o "$SCRATCH/exact_flat.exr" --no-depth
check "flat reference == flattened deep (oiiotool --diff)" \
  oiiotool "$SCRATCH/flat.exr" --ch R,G,B,A "$SCRATCH/exact_flat.exr" --ch R,G,B,A --diff --fail 1e-5 --failpercent 0

# Refusals: one line naming the file, exit 1, nothing left behind.
expect_error "missing scene" "nope.json: cannot open" "$tool" "$SCRATCH/nope.json" -o "$SCRATCH/x.exr"
echo '{"objects": [{"type": "sphere", "radius": -1}]}' > "$SCRATCH/bad.json"
expect_error "bad field" "bad.json: objects\[0\].radius: value -1 out of range" "$tool" "$SCRATCH/bad.json" -o "$SCRATCH/x.exr"
echo '{"objects": [{"type": "mesh", "file": "gone.obj"}]}' > "$SCRATCH/mesh.json"
expect_error "missing mesh" "mesh.json: objects\[0\].file: mesh file not found" "$tool" "$SCRATCH/mesh.json" -o "$SCRATCH/x.exr"
printf '{"objects": [' > "$SCRATCH/trunc.json"
expect_error "truncated JSON" "trunc.json: not valid JSON" "$tool" "$SCRATCH/trunc.json" -o "$SCRATCH/x.exr"
expect_error "crop outside the frame" "crop 0,0,200,10 is not inside" "$tool" "$scene" --resolution 96x54 --crop 0,0,200,10 -o "$SCRATCH/x.exr"
expect_error "existing output" "full.exr" "$tool" "$scene" -o "$SCRATCH/full.exr"
expect_error "unwritable folder" "/nonexistent/dir" "$tool" "$scene" --resolution 8x8 -o /nonexistent/dir/x.exr
check "no output left by failures" [ ! -e "$SCRATCH/x.exr" ]
check "no temporary files left" no_temp_files "$SCRATCH"
rc=0; "$tool" "$scene" --samples 3 -o "$SCRATCH/y.exr" 2>/dev/null || rc=$?
check "bad --samples is a usage error (2)" [ "$rc" = 2 ]
finish
