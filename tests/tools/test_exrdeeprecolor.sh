#!/usr/bin/env bash
# exrdeeprecolor as a process: recolouring with the image's own flatten keeps the picture (and,
# by colour, every sample), an alpha-only render takes a beauty's colour, --target-alpha, and
# every way it must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeeprecolor"
balls="$DATA/openexr-images/LowResLeftView_Balls.exr"
dcx="$DATA/opendcx/dcx_random.exr" # masks, mattes, overlapping volumes
alphaOnly="$DATA/oiio/testsuite_oiiotool-deep_src_deepalpha.exr"
small="$DATA/opendcx/dcx_paper_caseA.exr"
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }
dump() { oiiotool --dumpdata "$1" | tail -n +2; }
same() { grep -q PASS <(oiiotool "$1" "$2" --fail "$3" --diff); }

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--version" "$tool" --version

# With its own flatten: the picture stays; by colour every sample stays (as oiiotool prints them).
"$BIN/exrdeepflatten" "$dcx" -o "$SCRATCH/own.exr" --no-depth
"$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/alpha.exr" --threads 2
"$BIN/exrdeepflatten" "$SCRATCH/alpha.exr" -o "$SCRATCH/alpha_flat.exr" --no-depth
check "own flatten, by alpha: the same picture" same "$SCRATCH/own.exr" "$SCRATCH/alpha_flat.exr" 1e-5
"$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/colour.exr" --distribute colour --target-alpha
check "own flatten, by colour: every sample the same" cmp -s <(dump "$dcx") <(dump "$SCRATCH/colour.exr")
check "recoloured channels are float" grep -q '"name":"R","type":"float"' <("$BIN/exrdeepinfo" --json "$SCRATCH/colour.exr")
"$BIN/exrdeepflatten" "$balls" -o "$SCRATCH/balls_own.exr" --no-depth
"$tool" "$balls" "$SCRATCH/balls_own.exr" -o "$SCRATCH/balls_alpha.exr"
"$BIN/exrdeepflatten" "$SCRATCH/balls_alpha.exr" -o "$SCRATCH/balls_alpha_flat.exr" --no-depth
check "own flatten of a render, by alpha: the same picture" same "$SCRATCH/balls_own.exr" "$SCRATCH/balls_alpha_flat.exr" 1e-5

# An alpha-only deep render (Arnold) takes a beauty's colour: its flatten is the beauty.
"$BIN/exrdeepflatten" "$alphaOnly" -o "$SCRATCH/a.exr" --no-depth
oiiotool "$SCRATCH/a.exr" --ch A,A,A,A --chnames R,G,B,A --mulc 0.2,0.5,0.9,1 -o "$SCRATCH/beauty.exr"
"$tool" "$alphaOnly" "$SCRATCH/beauty.exr" -o "$SCRATCH/rgba.exr"
check "the beauty's colour channels are added" grep -q '"name":"G"' <("$BIN/exrdeepinfo" --json "$SCRATCH/rgba.exr")
check "the sample count is kept" [ "$(info "$SCRATCH/rgba.exr" samples)" = "$(info "$alphaOnly" samples)" ]
"$BIN/exrdeepflatten" "$SCRATCH/rgba.exr" -o "$SCRATCH/rgba_flat.exr" --no-depth
check "its flatten is the beauty" same "$SCRATCH/beauty.exr" "$SCRATCH/rgba_flat.exr" 1e-5

# --target-alpha: a beauty with 0.6 times the alpha rescales the samples to match.
oiiotool "$SCRATCH/beauty.exr" --mulc 0.6 -o "$SCRATCH/thin.exr"
"$tool" "$alphaOnly" "$SCRATCH/thin.exr" -o "$SCRATCH/thin_deep.exr" --target-alpha
"$BIN/exrdeepflatten" "$SCRATCH/thin_deep.exr" -o "$SCRATCH/thin_flat.exr" --no-depth
check "--target-alpha: the flattened alpha is the beauty's" same "$SCRATCH/thin.exr" "$SCRATCH/thin_flat.exr" 2e-5
"$tool" "$alphaOnly" "$SCRATCH/thin.exr" -o "$SCRATCH/thin_plain.exr"
"$BIN/exrdeepflatten" "$SCRATCH/thin_plain.exr" -o "$SCRATCH/thin_plain_flat.exr" --no-depth
check "without it the alpha stays the deep image's" grep -q PASS <(oiiotool "$SCRATCH/a.exr" --ch A "$SCRATCH/thin_plain_flat.exr" --ch A --diff)

# Warnings: colour where no sample shows is reported, on one line, and the tool succeeds.
oiiotool --pattern fill:color=1,1,1,1 160x120 4 --chnames R,G,B,A -o "$SCRATCH/white.exr"
"$tool" "$alphaOnly" "$SCRATCH/white.exr" -o "$SCRATCH/white_deep.exr" --target-alpha 2> "$SCRATCH/warn.txt"
check "lost colour is reported" grep -q "no deep sample shows" "$SCRATCH/warn.txt"
check "unreachable alpha is reported" grep -q "cannot reach" "$SCRATCH/warn.txt"

# Refusals and failures: exit 1, one line naming the file or problem, nothing left behind.
expect_error "deep image as the beauty" "is a deep image" "$tool" "$dcx" "$balls" -o "$SCRATCH/x.exr"
expect_error "flat image as the deep input" "not a deep image" "$tool" "$SCRATCH/own.exr" "$SCRATCH/own.exr" -o "$SCRATCH/x.exr"
expect_error "missing beauty" "nope.exr" "$tool" "$dcx" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr"
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/alpha.exr"
check "--force overwrites" "$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/alpha.exr" --force
expect_error "refuses to write over the beauty" "also an input" "$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/own.exr" --force
# A sample of the damaged files (test_robustness_matrix.sh runs every tool on all of them).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged deep $(basename "$f")" "$(basename "$f")" "$tool" "$f" "$SCRATCH/a.exr" -o "$SCRATCH/damaged.exr"
done
# Damaged beauties: the flat reader runs on every damaged file in test_robustness_matrix.sh (exrdeepen).
for f in NULL_pointer memory_DOS_2.1 oom_exr clusterfuzz-testcase-minimized-openexr_exrcheck_fuzzer-5539187979845632; do
  [ -e "$DATA/damaged/$f" ] || continue
  expect_error "damaged beauty $f" "$f" timeout 60 "$tool" "$small" "$DATA/damaged/$f" -o "$SCRATCH/damaged.exr"
done
# The per-pixel work limits: OpenDCX's random pixel (4, 0) holds 3 samples.
expect_error "a pixel over --max-steps-per-pixel names the file and the pixel" \
  "dcx_random.exr: recolor: pixel (4, 0): 3 samples overlap and need more than 5 compositing steps" \
  "$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/x.exr" --max-steps-per-pixel 5 --threads 1
"$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/limit0.exr" --target-alpha --max-steps-per-pixel 0 --max-pieces-per-pixel 0
"$tool" "$dcx" "$SCRATCH/own.exr" -o "$SCRATCH/limitd.exr" --target-alpha
check "under the default limits the file is the one of no limit" cmp -s "$SCRATCH/limitd.exr" "$SCRATCH/limit0.exr"
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
rc=0; "$tool" "$dcx" -o "$SCRATCH/x.exr" 2> /dev/null || rc=$?
check "a missing argument is a usage error (exit 2)" [ "$rc" -eq 2 ]
finish
