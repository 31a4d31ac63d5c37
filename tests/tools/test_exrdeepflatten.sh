#!/usr/bin/env bash
# exrdeepflatten as a process: help, exact values on the paper's pixel, formats, and every way
# it must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepflatten"
two="$SOURCE/samples/two_surfaces.exr"

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--version" "$tool" --version

# The paper's cases: A = 0.5 red, alpha 0.5; B = 0.5 red + 0.5 blue, alpha 1.
"$tool" "$two" -o "$SCRATCH/two.exr"
vals=$(oiiotool --dumpdata "$SCRATCH/two.exr" | grep -E '^ *Pixel')
echo "$vals"
check "case A is 0.5 red, alpha 0.5" grep -qE 'Pixel \(0, 0\): 0\.5(0*) 0(\.0*)? 0(\.0*)? 0\.5(0*) 1(\.0*)?$' <<< "$vals"
check "case B is 0.5 red + 0.5 blue, alpha 1" grep -qE 'Pixel \(1, 0\): 0\.5(0*) 0(\.0*)? 0\.5(0*) 1(\.0*)? 1(\.0*)?$' <<< "$vals"
"$tool" "$two" -o "$SCRATCH/two_legacy.exr" --legacy
vals=$(oiiotool --dumpdata "$SCRATCH/two_legacy.exr" | grep -E '^ *Pixel')
check "legacy flatten ignores masks (opaque red)" grep -qE 'Pixel \(1, 0\): 1(\.0*)? 0(\.0*)? 0(\.0*)? 1(\.0*)?' <<< "$vals"

# Formats keep the windows: EXR has the data window, PNG the display window.
"$tool" "$DATA/openexr-images/LowResLeftView_Balls.exr" -o "$SCRATCH/balls.exr" --half
check "EXR keeps the data window" grep -q "pixel data origin" <(oiiotool --info -v "$SCRATCH/balls.exr")
"$tool" "$DATA/openexr-images/LowResLeftView_Balls.exr" -o "$SCRATCH/balls.png"
check "PNG covers the display window" grep -q "1024 x  576" <(oiiotool --info "$SCRATCH/balls.png")
"$tool" "$DATA/oiio/testsuite_oiiotool-deep_src_deepalpha.exr" -o "$SCRATCH/tiled.tif" --bits 16 --filter mitchell
check "tiled input to 16-bit TIFF" grep -q "uint16" <(oiiotool --info "$SCRATCH/tiled.tif")

# EXR is written through OpenEXR, PNG/TIFF/JPEG through the OpenImageIO module loaded on demand.
balls="$DATA/openexr-images/LowResLeftView_Balls.exr"
"$tool" "$balls" -o "$SCRATCH/balls_float.exr"
windows() { oiiotool --info -v "$1" | grep -E "pixel data origin|full/display"; }
check "EXR: the input's data and display windows" cmp -s <(windows "$balls") <(windows "$SCRATCH/balls_float.exr")
check "EXR: ZIP compression" grep -q 'compression: "zip"' <(oiiotool --info -v "$SCRATCH/balls_float.exr")
oiiotool "$SCRATCH/balls_float.exr" -o "$SCRATCH/balls_oiio.exr"
check "EXR: the same pixels as the file rewritten by OpenImageIO" \
  oiiotool "$SCRATCH/balls_float.exr" "$SCRATCH/balls_oiio.exr" --diff --fail 0 --failpercent 0
check "half EXR: Z stays float" grep -q "channel list: R (half), G (half), B (half), A (half), Z (float)" \
  <(oiiotool --info -v "$SCRATCH/balls.exr")
oiiotool "$SCRATCH/balls_float.exr" --ch R,G,B,A -d half -o "$SCRATCH/balls_ref_half.exr"
check "half EXR: colour rounded to half as OpenImageIO rounds it" \
  oiiotool "$SCRATCH/balls.exr" --ch R,G,B,A "$SCRATCH/balls_ref_half.exr" --diff --fail 0 --failpercent 0
check "half EXR: Z bit for bit the float file's" \
  oiiotool "$SCRATCH/balls.exr" --ch Z "$SCRATCH/balls_float.exr" --ch Z --diff --fail 0 --failpercent 0
# loads_oiio CMD...: runs CMD (which must succeed) and tells whether it mapped libOpenImageIO.
loads_oiio() { LD_DEBUG=files "$@" > /dev/null 2> "$SCRATCH/ld_debug.txt" && grep -q libOpenImageIO "$SCRATCH/ld_debug.txt"; }
check "the tool does not link OpenImageIO" bash -c "! ldd '$tool' | grep -q libOpenImageIO"
check "--help does not load OpenImageIO" bash -c "LD_DEBUG=files '$tool' --help > /dev/null 2> '$SCRATCH/ld_debug.txt' && ! grep -q libOpenImageIO '$SCRATCH/ld_debug.txt'"
check "EXR output does not load OpenImageIO" bash -c "LD_DEBUG=files '$tool' '$two' -o '$SCRATCH/noload.exr' 2> '$SCRATCH/ld_debug.txt' && ! grep -q libOpenImageIO '$SCRATCH/ld_debug.txt'"
check "PNG output loads it (through the module)" loads_oiio "$tool" "$two" -o "$SCRATCH/load.png"
check "the PNG is 2 x 1, RGBA, 8 bits" grep -q "2 x    1, 4 channel, uint8 png" <(oiiotool --info "$SCRATCH/load.png")

# Refusals and failures: exit 1, one line naming the file, nothing left behind.
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$two" -o "$SCRATCH/two.exr"
check "--force overwrites" "$tool" "$two" -o "$SCRATCH/two.exr" --force
cp "$two" "$SCRATCH/in.exr"
expect_error "refuses to write over its input" "also an input" "$tool" "$SCRATCH/in.exr" -o "$SCRATCH/in.exr" --force
check "the input is untouched" cmp -s "$two" "$SCRATCH/in.exr"
expect_error "missing input" "nope.exr" "$tool" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr"
echo "not an exr" > "$SCRATCH/text.exr"
expect_error "non-EXR input" "text.exr" "$tool" "$SCRATCH/text.exr" -o "$SCRATCH/x.exr"
expect_error "flat EXR input" "not a deep image" "$tool" "$DATA/openexr-images/LowResLeftView_composited.exr" -o "$SCRATCH/x.exr"
expect_error "missing output folder" "does not exist" "$tool" "$two" -o "$SCRATCH/no/such/x.exr"
expect_error "unknown output format" "unknown output format" "$tool" "$two" -o "$SCRATCH/x.xyz"
# A small EXR fits in a stream's buffer until it is closed: a full disk must still be reported
# (it used to leave an empty file and exit 0). Needs a private tmpfs mount (unshare -rm).
mkdir -p "$SCRATCH/full"
if unshare -rm sh -c "mount -t tmpfs -o size=16k tmpfs '$SCRATCH/full'" 2> /dev/null; then
  rc=0
  unshare -rm bash -c 'mount -t tmpfs -o size=16k tmpfs "$1" && { cat /dev/zero > "$1/filler"; } 2> /dev/null
    rc=0; "$2" "$3" -o "$1/small.exr" 2> "$4" || rc=$?; ls -A "$1" | grep -vx filler > "$5"; exit $rc' \
    _ "$SCRATCH/full" "$tool" "$two" "$SCRATCH/full_err.txt" "$SCRATCH/full_left.txt" || rc=$?
  check "full disk, small EXR: exit 1 naming the output" bash -c "[ $rc -eq 1 ] && grep -q 'small.exr: cannot write: No space left' '$SCRATCH/full_err.txt'"
  check "full disk, small EXR: nothing left behind" [ ! -s "$SCRATCH/full_left.txt" ]
else
  echo "info: no private tmpfs mount here; full-disk case skipped"
fi
# A sample of the damaged files (test_robustness_matrix.sh runs every tool on all of them).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged $(basename "$f")" "$(basename "$f")" "$tool" "$f" -o "$SCRATCH/damaged.exr"
done
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
# The per-pixel work limit: OpenDCX's random pixel (7, 0) holds 5 overlapping samples.
dcx="$DATA/opendcx/dcx_random.exr"
expect_error "a pixel over --max-steps-per-pixel names the file and the pixel" \
  "dcx_random.exr: pixel (7, 0): 5 samples overlap and need more than 20 compositing steps" \
  "$tool" "$dcx" -o "$SCRATCH/x.exr" --max-steps-per-pixel 20 --threads 1 # the first such pixel in row order
check "the default limit flattens it" "$tool" "$dcx" -o "$SCRATCH/dcx.exr"
check "--max-steps-per-pixel 0 (no limit) gives the same pixels" bash -c \
  "'$tool' '$dcx' -o '$SCRATCH/dcx0.exr' --max-steps-per-pixel 0 && oiiotool '$SCRATCH/dcx.exr' '$SCRATCH/dcx0.exr' --fail 0 --diff"
rc=0; "$tool" 2> /dev/null || rc=$?
check "usage error exits 2" [ "$rc" -eq 2 ]
finish
