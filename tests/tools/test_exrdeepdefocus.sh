#!/usr/bin/env bash
# exrdeepdefocus as a process: on a small render of the defocus scene, flat and deep outputs agree,
# a tiny aperture changes nothing, the camera comes from the file's attributes, threads do not
# change the bits, the work limits apply, and every way it must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepdefocus"
in="$SCRATCH/in.exr"

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help names the header attributes" grep -q "sensorOverallDimensions" <<< "$out"
check "--version" "$tool" --version

"$BIN/deeprender" "$SOURCE/samples/scenes/defocus_pinhole.json" -o "$in" --resolution 64x36 --aov id --quiet
cam=(--focal-length 50 --fstop 1 --focus-distance 6)

# The scene is opaque everywhere: the blurred card reveals the wall behind it, no holes, and the
# borders keep their brightness (the edge pixels continue beyond the frame).
"$tool" "$in" -o "$SCRATCH/far.exr" "${cam[@]}" 2> "$SCRATCH/log.txt"
check "summary on stderr" grep -q "largest CoC" "$SCRATCH/log.txt"
minA=$(oiiotool "$SCRATCH/far.exr" --ch A --printstats | sed -n 's/.*Stats Min: *\([0-9.e+-]*\).*/\1/p')
echo "min alpha $minA"
check "opaque everywhere after defocus" awk -v a="$minA" 'BEGIN { exit !(a > 0.9999) }'
check "the flat EXR has Z" grep -q "Z" <(oiiotool --info -v "$SCRATCH/far.exr")

# A pinhole-like aperture changes nothing: the same as flattening.
"$BIN/exrdeepflatten" "$in" -o "$SCRATCH/flat.exr"
"$tool" "$in" -o "$SCRATCH/tiny.exr" --focal-length 50 --fstop 100000 --focus-distance 6 --quiet
check "f/100000 equals the flattened input" oiiotool "$SCRATCH/tiny.exr" --ch R,G,B,A "$SCRATCH/flat.exr" --ch R,G,B,A --fail 1e-6 --diff

# Deep output: a deep file whose flattening is the flat output; identical for 1 and 2 threads.
"$tool" "$in" -o "$SCRATCH/deep1.exr" "${cam[@]}" --deep --threads 1 --quiet
"$tool" "$in" -o "$SCRATCH/deep2.exr" "${cam[@]}" --deep --threads 2 --quiet
check "--deep writes a deep image" grep -q deepscanline <(exrheader "$SCRATCH/deep1.exr")
check "identical bits for 1 and 2 threads" cmp -s "$SCRATCH/deep1.exr" "$SCRATCH/deep2.exr"
"$BIN/exrdeepflatten" "$SCRATCH/deep1.exr" -o "$SCRATCH/deep1_flat.exr"
check "flattening the deep output gives the flat output" oiiotool "$SCRATCH/deep1_flat.exr" --ch R,G,B,A "$SCRATCH/far.exr" --ch R,G,B,A --fail 1e-6 --diff

# Camera values from the file's standard attributes (focus in metres, aperture in f-stops).
exrstdattr -focus 6 -aperture 1 "$in" "$SCRATCH/attr.exr"
"$tool" "$SCRATCH/attr.exr" -o "$SCRATCH/attr_out.exr" --focal-length 50 2> "$SCRATCH/log.txt"
check "the summary names the attributes read" grep -q "from the file: focus, aperture" "$SCRATCH/log.txt"
check "attributes give the same image as the options" oiiotool "$SCRATCH/attr_out.exr" --ch R,G,B,A "$SCRATCH/far.exr" --ch R,G,B,A --fail 1e-6 --diff
"$tool" "$SCRATCH/attr.exr" -o "$SCRATCH/attr_near.exr" --focal-length 50 --focus-distance 1.2 --quiet
check "an option overrides the attribute" bash -c "! oiiotool '$SCRATCH/attr_near.exr' '$SCRATCH/attr_out.exr' --fail 1e-3 --diff > /dev/null"

# The other knobs run and write PNG.
check "polygon aperture to PNG" "$tool" "$in" -o "$SCRATCH/poly.png" "${cam[@]}" --blades 5 --rotation 10 --quiet
check "gather preview" "$tool" "$in" -o "$SCRATCH/gather.png" "${cam[@]}" --method gather --quiet
check "quality 1, clamped radius" "$tool" "$in" -o "$SCRATCH/q1.exr" "${cam[@]}" --quality 1 --max-radius 2 --quiet
check "PNG covers the display window" grep -q "64 x   36" <(oiiotool --info "$SCRATCH/poly.png")

# Refusals and failures: exit 1, one line naming the file, nothing left behind.
expect_error "no focus distance anywhere" "no 'focus' attribute" "$tool" "$in" -o "$SCRATCH/x.exr" --fstop 2
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$in" -o "$SCRATCH/far.exr" "${cam[@]}"
check "--force overwrites" "$tool" "$in" -o "$SCRATCH/far.exr" "${cam[@]}" --force --quiet
expect_error "refuses to write over its input" "also an input" "$tool" "$in" -o "$in" "${cam[@]}" --force
expect_error "--deep needs an EXR" "needs an .exr" "$tool" "$in" -o "$SCRATCH/x.png" "${cam[@]}" --deep
expect_error "two blades" "blades" "$tool" "$in" -o "$SCRATCH/x.exr" "${cam[@]}" --blades 2
expect_error "missing input" "nope.exr" "$tool" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr" "${cam[@]}"
expect_error "flat EXR input" "not a deep image" "$tool" "$DATA/openexr-images/LowResLeftView_composited.exr" -o "$SCRATCH/x.exr" "${cam[@]}"
# The per-pixel work limits (64 steps: one scattered piece an output pixel; on one thread the
# first pixel over it in row order).
expect_error "a pixel over --max-steps-per-pixel names the file and the pixel" \
  "in.exr: defocus: pixel (26, 4): 2 samples overlap and need more than 64 compositing steps" \
  "$tool" "$in" -o "$SCRATCH/x.exr" "${cam[@]}" --max-steps-per-pixel 64 --threads 1 --quiet
check "no limits (0) give the same pixels" bash -c \
  "'$tool' '$in' -o '$SCRATCH/nolimit.exr' ${cam[*]} --max-steps-per-pixel 0 --max-pieces-per-pixel 0 --quiet && oiiotool '$SCRATCH/far.exr' '$SCRATCH/nolimit.exr' --fail 0 --diff"
# A sample of the damaged files (test_robustness_matrix.sh runs every tool against more).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged $(basename "$f")" "$(basename "$f")" "$tool" "$f" -o "$SCRATCH/damaged.exr" "${cam[@]}"
done
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/x.png' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
rc=0; "$tool" "$in" -o "$SCRATCH/x.exr" "${cam[@]}" --quality 3 2> /dev/null || rc=$?
check "bad quality is a usage error (exit 2)" [ "$rc" -eq 2 ]
rc=0; "$tool" 2> /dev/null || rc=$?
check "usage error exits 2" [ "$rc" -eq 2 ]
finish
