#!/usr/bin/env bash
# exrdeepen as a process: the same samples as oiiotool --deepen on a flat image with Z, flatten
# of the result gives the flat image back, constant depth, unpremultiplied input, mask and flags,
# and every way it must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepen"
balls="$DATA/openexr-images/LowResLeftView_Balls.exr"
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }
dump() { oiiotool --dumpdata "$1" | tail -n +2; }

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--version" "$tool" --version

# A flat image with Z (a flattened shared file): the same samples as oiiotool --deepen.
"$BIN/exrdeepflatten" "$balls" -o "$SCRATCH/flat.exr"
"$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/deep.exr" --threads 2
oiiotool "$SCRATCH/flat.exr" --deepen -o "$SCRATCH/oiio.exr"
check "the same samples as oiiotool --deepen" cmp -s <(dump "$SCRATCH/deep.exr") <(dump "$SCRATCH/oiio.exr")
check "one sample per covered pixel" [ "$(info "$SCRATCH/deep.exr" max_samples_per_pixel)" = 1 ]
check "legacy output without masks" [ "$(info "$SCRATCH/deep.exr" has_masks)" = False ]
# Flattening gives the flat image back (Z included: empty pixels are +inf on both sides).
"$BIN/exrdeepflatten" "$SCRATCH/deep.exr" -o "$SCRATCH/back.exr"
check "flatten of the result is the flat image" grep -q PASS <(oiiotool "$SCRATCH/flat.exr" "$SCRATCH/back.exr" --diff)

# EXR input is read through OpenEXR; other formats through the OpenImageIO module, on demand.
check "the tool does not link OpenImageIO" bash -c "! ldd '$tool' | grep -q libOpenImageIO"
check "EXR input does not load OpenImageIO" bash -c "LD_DEBUG=files '$tool' '$SCRATCH/flat.exr' -o '$SCRATCH/noload.exr' 2> '$SCRATCH/ld_debug.txt' && ! grep -q libOpenImageIO '$SCRATCH/ld_debug.txt'"
check "EXR input through OpenEXR: the same deep image" cmp -s <(dump "$SCRATCH/deep.exr") <(dump "$SCRATCH/noload.exr")
oiiotool --pattern fill:color=0.5,0.25,1,1 3x2 4 --chnames R,G,B,A -d uint8 -o "$SCRATCH/in.png"
check "PNG input loads it (through the module)" bash -c "LD_DEBUG=files '$tool' '$SCRATCH/in.png' -o '$SCRATCH/png_deep.exr' --z 3 2> '$SCRATCH/ld_debug.txt' && grep -q libOpenImageIO '$SCRATCH/ld_debug.txt'"
check "PNG input (through the module): one sample a pixel" [ "$(info "$SCRATCH/png_deep.exr" samples)" = 6 ]
check "PNG input: its values" grep -q "Pixel (2, 1): 1 samples : R=0.5019608 G=0.2509804 B=1 A=1 Z=3" <(dump "$SCRATCH/png_deep.exr")

# No Z channel: a constant depth (oiiotool --deepen fails on such an image in 2.4.7).
"$BIN/exrdeepflatten" "$balls" -o "$SCRATCH/noz.exr" --no-depth
"$tool" "$SCRATCH/noz.exr" -o "$SCRATCH/const.exr" --z 12.5
check "--z: every sample at that depth" bash -c "oiiotool --dumpdata '$SCRATCH/const.exr' | grep samples | grep -v ' 0 samples' | grep -v -q 'Z=12.5'; [ \$? -eq 1 ]"
check "--z: same sample count as with Z" [ "$(info "$SCRATCH/const.exr" samples)" = "$(info "$SCRATCH/deep.exr" samples)" ]
"$tool" "$SCRATCH/noz.exr" -o "$SCRATCH/default.exr"
check "no Z and no --z: depth 1" grep -q "Z=1$" <(dump "$SCRATCH/default.exr")

# Unpremultiplied input, full masks and the hard-surface flag.
oiiotool --pattern fill:color=0.5,0.25,1,0.5 2x2 4 --chnames R,G,B,A -o "$SCRATCH/straight.exr"
"$tool" "$SCRATCH/straight.exr" -o "$SCRATCH/premult.exr" --unpremultiplied --full-mask --hard-surface
check "--unpremultiplied premultiplies" grep -q "Pixel (0, 0): 1 samples : R=0.25 G=0.125 B=0.5 A=0.5 Z=1 " <(dump "$SCRATCH/premult.exr")
check "--full-mask writes full masks" [ "$(info "$SCRATCH/premult.exr" full_masks)" = 4 ]
check "--hard-surface flags the samples" [ "$(info "$SCRATCH/premult.exr" hard_surface)" = 4 ]

# A named depth channel.
oiiotool "$SCRATCH/straight.exr" --ch R,G,B,A,depth=A -o "$SCRATCH/named.exr"
"$tool" "$SCRATCH/named.exr" -o "$SCRATCH/named_deep.exr" --z-channel depth
check "--z-channel: depth from that channel" grep -q "Z=0.5" <(dump "$SCRATCH/named_deep.exr")

# Refusals and failures: exit 1, one line naming the file or problem, nothing left behind.
expect_error "missing --z-channel" "no channel 'Zdepth'" "$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/x.exr" --z-channel Zdepth
expect_error "deep input" "is a deep image" "$tool" "$balls" -o "$SCRATCH/x.exr"
expect_error "missing input" "nope.exr" "$tool" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr"
echo "not an image" > "$SCRATCH/text.exr"
expect_error "not an image" "text.exr" "$tool" "$SCRATCH/text.exr" -o "$SCRATCH/x.exr"
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/deep.exr"
check "--force overwrites" "$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/deep.exr" --force
expect_error "refuses to write over its input" "also an input" "$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/flat.exr" --force
# A sample of the damaged files (test_robustness_matrix.sh runs every tool on all of them).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged $(basename "$f")" "$(basename "$f")" timeout 60 "$tool" "$f" -o "$SCRATCH/damaged.exr"
done
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
rc=0; "$tool" "$SCRATCH/flat.exr" -o "$SCRATCH/x.exr" --z 1 --z-channel Z 2> /dev/null || rc=$?
check "--z with --z-channel is a usage error (exit 2)" [ "$rc" -eq 2 ]
finish
