#!/usr/bin/env bash
# exrdeeptransform as a process: help, exact translations and quarter turns checked with oiiotool,
# flattened totals kept by a half-pixel move, the box filter's partial-coverage flags, thread
# independence, and every way it must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeeptransform"
trunks="$DATA/openexr-images/LowResLeftView_Trunks.exr"
dcx="$DATA/opendcx/dcx_random.exr"
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }
dump() { oiiotool --dumpdata "$1" | tail -n +2; }

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help documents the matrix convention" grep -q "x' = a x + b y + c" <<< "$out"
check "--version" "$tool" --version

# An integer translation moves every sample bit for bit; the opposite one gives the file back.
"$tool" "$trunks" -o "$SCRATCH/moved.exr" --translate 7,-3 --threads 2
check "translation keeps the sample count" [ "$(info "$SCRATCH/moved.exr" samples)" = "$(info "$trunks" samples)" ]
check "translation moves the data window" grep -q "'min': \[7, 138\]" <<< "$(info "$SCRATCH/moved.exr" data_window)"
"$tool" "$SCRATCH/moved.exr" -o "$SCRATCH/back.exr" --translate -7,3
dump "$trunks" > "$SCRATCH/orig.txt"
dump "$SCRATCH/back.exr" > "$SCRATCH/back.txt"
check "translating back gives every sample back (oiiotool)" cmp -s "$SCRATCH/orig.txt" "$SCRATCH/back.txt"

# Four quarter turns about a pixel corner give OpenDCX's masks back, bit for bit as oiiotool reads them.
cp "$dcx" "$SCRATCH/turn0.exr"
for i in 1 2 3 4; do
  "$tool" "$SCRATCH/turn$((i - 1)).exr" -o "$SCRATCH/turn$i.exr" --rotate 90 --center 16,16
done
check "one quarter turn changes the masks" bash -c "! cmp -s <(oiiotool --dumpdata '$dcx' | tail -n +2) <(oiiotool --dumpdata '$SCRATCH/turn1.exr' | tail -n +2)"
check "four quarter turns give the file back" cmp -s <(dump "$dcx") <(dump "$SCRATCH/turn4.exr")

# Half a pixel: samples split in two, the flattened sums stay (oiiotool --stats averages).
"$tool" "$trunks" -o "$SCRATCH/half.exr" --translate 0.5,0
check "a half-pixel move splits samples" [ "$(info "$SCRATCH/half.exr" samples)" -gt "$(info "$trunks" samples)" ]
check "a half-pixel move writes masks" [ "$(info "$SCRATCH/half.exr" has_masks)" = True ]
"$BIN/exrdeepflatten" "$trunks" -o "$SCRATCH/orig_flat.exr" --no-depth
"$BIN/exrdeepflatten" "$SCRATCH/half.exr" -o "$SCRATCH/half_flat.exr" --no-depth
# Sum of each channel: the stats' average times the pixel count (the average has 4-6 digits).
sums() { oiiotool --stats "$1" | python3 -c "
import sys, re
t = sys.stdin.read()
w, h = map(int, re.search(r'(\d+) x +(\d+)', t).groups())
print(' '.join(repr(float(v) * w * h) for v in re.search(r'Stats Avg: ([0-9. e+-]+)', t).group(1).split()))"; }
close() { python3 -c "
import sys
a, b = [list(map(float, s.split())) for s in sys.argv[1:3]]
sys.exit(0 if len(a) == len(b) and all(abs(x - y) <= 2e-3 * abs(x) for x, y in zip(a, b)) else 1)" "$1" "$2"; }
check "the flattened totals are kept" close "$(sums "$SCRATCH/orig_flat.exr")" "$(sums "$SCRATCH/half_flat.exr")"

# Box filter: partial coverage goes to the additive flag and the partial-coverage count.
"$tool" "$trunks" -o "$SCRATCH/box.exr" --translate 0.3,0 --filter box --box-points 2
check "box writes additive fragments" [ "$(info "$SCRATCH/box.exr" additive)" -gt 0 ]
check "box writes partial counts" [ "$(info "$SCRATCH/box.exr" partial_count)" = "$(info "$SCRATCH/box.exr" additive)" ]
"$tool" "$trunks" -o "$SCRATCH/near.exr" --translate 0.3,0
check "nearest writes no partial counts" [ "$(info "$SCRATCH/near.exr" partial_count)" = 0 ]

# Scale, matrix and thread count.
"$tool" "$DATA/oiio/testsuite_iinfo_src_tinydeep.exr" -o "$SCRATCH/big.exr" --scale 2 --center 0,0
check "--scale 2 doubles the data window" grep -q "'max': \[7, 7\]" <<< "$(info "$SCRATCH/big.exr" data_window)"
"$tool" "$dcx" -o "$SCRATCH/m1.exr" --matrix 0.9,0.2,1.5,-0.1,1.1,0.25 --threads 1
"$tool" "$dcx" -o "$SCRATCH/m2.exr" --matrix 0.9,0.2,1.5,-0.1,1.1,0.25 --threads 2
check "same samples for any thread count" cmp -s <(dump "$SCRATCH/m1.exr") <(dump "$SCRATCH/m2.exr")

# Refusals and failures: exit 1, one line naming the problem, nothing left behind.
expect_error "no transform given" "give one of" "$tool" "$trunks" -o "$SCRATCH/x.exr"
expect_error "singular matrix" "singular" "$tool" "$trunks" -o "$SCRATCH/x.exr" --matrix 1,2,0,2,4,0
expect_error "bad --translate" "--translate" "$tool" "$trunks" -o "$SCRATCH/x.exr" --translate 1
expect_error "bad --center" "--center" "$tool" "$trunks" -o "$SCRATCH/x.exr" --rotate 10 --center a,b
expect_error "huge output" "more than the limit" "$tool" "$trunks" -o "$SCRATCH/x.exr" --scale 2000
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$trunks" -o "$SCRATCH/moved.exr" --translate 1,0
check "--force overwrites" "$tool" "$trunks" -o "$SCRATCH/moved.exr" --translate 1,0 --force
cp "$dcx" "$SCRATCH/in.exr"
expect_error "refuses to write over its input" "also an input" "$tool" "$SCRATCH/in.exr" -o "$SCRATCH/in.exr" --force --translate 1,0
check "the input is untouched" cmp -s "$dcx" "$SCRATCH/in.exr"
expect_error "missing input" "nope.exr" "$tool" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr" --translate 1,0
expect_error "flat EXR input" "not a deep image" "$tool" "$DATA/openexr-images/LowResLeftView_composited.exr" -o "$SCRATCH/x.exr" --translate 1,0
# A sample of the damaged files (test_robustness_matrix.sh runs every tool on all of them).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged $(basename "$f")" "$(basename "$f")" "$tool" "$f" -o "$SCRATCH/damaged.exr" --translate 1,0
done
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
rc=0; "$tool" "$trunks" -o "$SCRATCH/x.exr" --translate 1,0 --scale 2 2> /dev/null || rc=$?
check "two transforms is a usage error (exit 2)" [ "$rc" -eq 2 ]
rc=0; "$tool" "$trunks" -o "$SCRATCH/x.exr" --filter bilinear --translate 1,0 2> /dev/null || rc=$?
check "an unknown filter is a usage error (exit 2)" [ "$rc" -eq 2 ]
finish
