#!/usr/bin/env bash
# exrdeepcollapse as a process: help, the numbers it prints (checked against exrdeepinfo and
# against flattening both files and diffing them with oiiotool), the options, and every way it
# must refuse or fail cleanly.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepcollapse"
arnold="$DATA/exrflatten/sample2.exr" # Arnold, 500x500, Z/ZBack and a UINT id channel
# info FILE KEY: one field of exrdeepinfo's JSON for part 0.
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help lists --max-samples" grep -q -- "--max-samples" <<< "$out"
check "--version" "$tool" --version

# Default (exact): nothing merges in this file and the flattened image is unchanged.
out=$("$tool" "$arnold" -o "$SCRATCH/exact.exr"); echo "$out"
check "exact: sample count unchanged" grep -q "samples: *48650 -> 48650 " <<< "$out"
check "exact: no flattened error" grep -q "flattened error: max 0, mean 0," <<< "$out"
check "exact: file holds the printed count" [ "$(info "$SCRATCH/exact.exr" samples)" = 48650 ]

# Tolerances and a limit: fewer samples, the printed count is the file's, the error is real.
out=$("$tool" "$arnold" -o "$SCRATCH/small.exr" --z-tolerance 0.01 --z-relative --color-tolerance off \
      --alpha-tolerance 0.01 --id-channel id --max-samples 2 --threads 2); echo "$out"
after=$(sed -n 's/^samples: *[0-9]* -> \([0-9]*\).*/\1/p' <<< "$out")
check "tolerances: fewer samples" [ "$after" -lt 48650 ]
check "tolerances: file holds the printed count" [ "$(info "$SCRATCH/small.exr" samples)" = "$after" ]
size=$(stat -c %s "$SCRATCH/small.exr")
check "printed output size is the file's" grep -q "file size: *$(stat -c %s "$arnold") -> $size bytes" <<< "$out"
max=$(sed -n 's/^flattened error: max \([0-9.e+-]*\),.*/\1/p' <<< "$out")
check "tolerances: some error" python3 -c "import sys; sys.exit(not 0 < float('$max') < 0.05)"
check "limit line printed" grep -q "^sample limit: .* 0 pixels above 2" <<< "$out"
check "at most 2 samples a pixel" python3 - "$BIN/exrdeepinfo" "$SCRATCH/small.exr" <<'PY'
import json, subprocess, sys
d = json.loads(subprocess.run([sys.argv[1], "--json", sys.argv[2]], capture_output=True, text=True).stdout.splitlines()[0])
sys.exit(0 if d["max_samples_per_pixel"] <= 2 else 1)
PY
# --no-report: the same file, the counts printed, the flattened error not measured.
out=$("$tool" "$arnold" -o "$SCRATCH/small_quiet.exr" --z-tolerance 0.01 --z-relative --color-tolerance off \
      --alpha-tolerance 0.01 --id-channel id --max-samples 2 --threads 2 --no-report); echo "$out"
check "--no-report: the same file" cmp "$SCRATCH/small.exr" "$SCRATCH/small_quiet.exr"
check "--no-report: the same counts" grep -q "samples: *48650 -> $after " <<< "$out"
check "--no-report: no error measured" grep -q "^flattened error: not measured" <<< "$out"
# Cross-check the printed max error: flatten both files, let oiiotool measure the difference.
"$BIN/exrdeepflatten" "$arnold" -o "$SCRATCH/a.exr" --no-depth
"$BIN/exrdeepflatten" "$SCRATCH/small.exr" -o "$SCRATCH/b.exr" --no-depth
diffmax=$( (oiiotool --diff "$SCRATCH/a.exr" "$SCRATCH/b.exr" || true) | sed -n 's/.*Max error *= *\([0-9.e+-]*\).*/\1/p')
echo "oiiotool max error: $diffmax, tool: $max"
check "printed max error matches oiiotool's diff" python3 -c "import sys; sys.exit(abs(float('$diffmax') - float('$max')) > 1e-6)"

# The recommended preset, and explicit options overriding it (back to exact).
out=$("$tool" "$arnold" -o "$SCRATCH/rec.exr" --preset recommended); echo "$out"
rec=$(sed -n 's/^samples: *[0-9]* -> \([0-9]*\).*/\1/p' <<< "$out")
check "--preset recommended collapses" [ "$rec" -lt 48650 ]
check "--preset recommended caps at 16" grep -q "pixels above 16" <<< "$out"
out=$("$tool" "$arnold" -o "$SCRATCH/rec0.exr" --preset recommended --z-tolerance 0 --alpha-tolerance 0 \
      --color-tolerance 0 --max-samples 0)
check "explicit options override the preset" grep -q "samples: *48650 -> 48650 " <<< "$out"

# The paper's pixels with K = 1: each pixel becomes one sample and the flattened result stays.
out=$("$tool" "$SOURCE/samples/two_surfaces.exr" -o "$SCRATCH/two.exr" --max-samples 1)
check "K = 1: 4 samples -> 2" grep -q "samples: *4 -> 2 " <<< "$out"
check "K = 1 on a pixel alone changes no flattened value" grep -q "flattened error: max 0," <<< "$out"

# Refusals and failures: exit 1, one line naming the file or option, nothing left behind.
expect_error "refuses to overwrite without --force" "already exists" "$tool" "$arnold" -o "$SCRATCH/exact.exr"
check "--force overwrites" "$tool" "$arnold" -o "$SCRATCH/exact.exr" --force
expect_error "refuses to write over its input" "also an input" "$tool" "$SCRATCH/exact.exr" -o "$SCRATCH/exact.exr" --force
expect_error "bad tolerance" "--z-tolerance" "$tool" "$arnold" -o "$SCRATCH/x.exr" --z-tolerance abc
rc=0; "$tool" "$arnold" -o "$SCRATCH/x.exr" --preset fast 2> /dev/null || rc=$?
check "unknown preset is a usage error (exit 2)" [ "$rc" -eq 2 ]
expect_error "negative tolerance" "--alpha-tolerance" "$tool" "$arnold" -o "$SCRATCH/x.exr" --alpha-tolerance -1
expect_error "missing id channel" "no id channel 'objid'" "$tool" "$arnold" -o "$SCRATCH/x.exr" --id-channel objid
expect_error "missing normal channels" "normal" "$tool" "$arnold" -o "$SCRATCH/x.exr" --normal-tolerance 30
expect_error "missing input" "nope.exr" "$tool" "$SCRATCH/nope.exr" -o "$SCRATCH/x.exr"
expect_error "flat EXR input" "not a deep image" "$tool" "$DATA/openexr-images/LowResLeftView_composited.exr" -o "$SCRATCH/x.exr"
# A sample of the damaged files (test_robustness_matrix.sh runs every tool on all of them).
i=0
for f in "$DATA"/damaged/*; do
  case "$f" in *.rst) continue ;; esac
  i=$((i + 1)); [ $((i % 20)) -eq 1 ] || continue
  expect_error "damaged $(basename "$f")" "$(basename "$f")" "$tool" "$f" -o "$SCRATCH/damaged.exr"
done
# The per-pixel work limits: OpenDCX's random pixel (0, 0) holds 4 samples.
dcx="$DATA/opendcx/dcx_random.exr"
expect_error "a pixel over --max-steps-per-pixel names the file and the pixel" \
  "dcx_random.exr: collapse: pixel (0, 0): 4 samples overlap and need more than 20 compositing steps" \
  "$tool" "$dcx" -o "$SCRATCH/x.exr" --max-samples 1 --max-steps-per-pixel 20 --threads 1
expect_error "a pixel over --max-pieces-per-pixel names the file and the pixel" \
  "dcx_random.exr: collapse: pixel (0, 0): 4 samples overlap and would be cut into more than 100 pieces" \
  "$tool" "$dcx" -o "$SCRATCH/x.exr" --max-pieces-per-pixel 100 --threads 1
"$tool" "$dcx" -o "$SCRATCH/dcx.exr" --max-samples 1 -q > /dev/null
"$tool" "$dcx" -o "$SCRATCH/dcx0.exr" --max-samples 1 -q --max-steps-per-pixel 0 --max-pieces-per-pixel 0 > /dev/null
check "under the default limits the file is the one of no limit" cmp -s "$SCRATCH/dcx.exr" "$SCRATCH/dcx0.exr"
check "no output or temporary file left after failures" bash -c "[ ! -e '$SCRATCH/x.exr' ] && [ ! -e '$SCRATCH/damaged.exr' ] && ! ls -A '$SCRATCH' | grep -q tmp"
rc=0; "$tool" 2> /dev/null || rc=$?
check "usage error exits 2" [ "$rc" -eq 2 ]
finish
