#!/usr/bin/env bash
# deepfarm --comp --local: the sample spec (samples/comp/holdout-defocus.json: holdout by a set
# element, merge, collapse, defocus, flatten to PNG) runs on each frame after its merge; every
# output is cmp-equal to the same tools run by hand on the whole-frame render. Then the spec's
# one-line errors, a comp that fails (a missing element) and resume of the comp alone. With the
# build's Python module, the same farm run also runs samples/comp/holdout-defocus.py as a "python"
# step (its outputs cmp-equal to the script run by hand and to the JSON steps'), and a failing
# script's comp is named by status and rerun by resume.
source "$(dirname "$0")/lib.sh"
tool="$BIN/deepfarm"
res=64x36

# The foreground (sphere and ground) is the farm's render; the set (the box) is an element
# rendered beforehand, one file a frame, as the spec's "set/frame.%04d.exr" names it.
python3 - "$SOURCE/samples/scenes/intersection.json" "$SCRATCH" << 'PY'
import json, sys
scene = json.load(open(sys.argv[1]))
for frame in (1, 2):
    fg = json.loads(json.dumps(scene))
    fg["objects"][2]["transform"]["translate"][0] = 0.5 + 0.3 * (frame - 1)
    fg["objects"] = [o for o in fg["objects"] if o["name"] != "red_box"]
    json.dump(fg, open(f"{sys.argv[2]}/fg.{frame:04d}.json", "w"))
    box = json.loads(json.dumps(scene))
    box["objects"] = [o for o in box["objects"] if o["name"] == "red_box"]
    box["objects"][0]["transform"]["translate"][0] = -0.4 + 0.2 * (frame - 1)
    json.dump(box, open(f"{sys.argv[2]}/set.{frame:04d}.json", "w"))
PY
mkdir -p "$SCRATCH/set"
cp "$SOURCE/samples/comp/holdout-defocus.json" "$SCRATCH/spec.json"
python=no
if [ -d "$BIN/../python/libdeep" ] && /usr/bin/python3 -c "import OpenImageIO" 2> /dev/null; then
  python=yes
  export DEEPFARM_PYTHON=/usr/bin/python3
  python3 - "$SCRATCH/spec.json" "$SOURCE/samples/comp/holdout-defocus.py" << 'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
spec["steps"].append({"op": "python", "script": sys.argv[2], "inputs": ["render", "set"],
                      "output": "py"})
json.dump(spec, open(sys.argv[1], "w"))
PY
else
  echo "skip: the python step (no $BIN/../python/libdeep, or no OpenImageIO for /usr/bin/python3)"
fi
for f in 0001 0002; do
  "$BIN/deeprender" "$SCRATCH/set.$f.json" --resolution $res -o "$SCRATCH/set/frame.$f.exr" --quiet
done

rc=0
"$tool" submit "$SCRATCH/fg.%04d.json" --frames 1-2 --tiles 2x2 --resolution $res -o "$SCRATCH/job" \
  --comp "$SCRATCH/spec.json" --local --quiet > "$SCRATCH/job.report" 2> "$SCRATCH/job.err" || rc=$?
cat "$SCRATCH/job.report" "$SCRATCH/job.err"
check "comp: exit 0, both frames done" bash -c "[ $rc = 0 ] && grep -q '^2 of 2 frames done, 0 failed' '$SCRATCH/job.report'"
check "comp: comp.sh and comp.tsv written" bash -c "[ -x '$SCRATCH/job/scripts/comp.sh' ] && [ \$(wc -l < '$SCRATCH/job/comp.tsv') = 2 ]"
# The same steps by hand on one machine, on the whole-frame render.
for f in 0001 0002; do
  h=$SCRATCH/hand.$f
  mkdir -p "$h"
  "$BIN/deeprender" "$SCRATCH/fg.$f.json" --resolution $res -o "$h/render.exr" --quiet
  "$BIN/exrdeepholdout" "$h/render.exr" "$SCRATCH/set/frame.$f.exr" -o "$h/held.exr" --quiet
  "$BIN/exrdeepmerge" "$h/held.exr" "$SCRATCH/set/frame.$f.exr" -o "$h/comp.exr" --quiet
  "$BIN/exrdeepcollapse" "$h/comp.exr" -o "$h/small.exr" --preset recommended > /dev/null 2>&1
  "$BIN/exrdeepdefocus" "$h/small.exr" -o "$h/dof.exr" --deep --focal-length 50 --fstop 2.8 --focus-distance 6 --quiet
  "$BIN/exrdeepflatten" "$h/small.exr" -o "$h/small.png" > /dev/null 2>&1 # (not a step: the defocus must show)
  "$BIN/exrdeepflatten" "$h/dof.exr" -o "$h/final.png" > /dev/null 2>&1
  check "comp: frame $f == the whole-frame render" cmp "$h/render.exr" "$SCRATCH/job/frame.$f.exr"
  for step in held.exr comp.exr small.exr dof.exr final.png; do
    check "comp: frame $f: ${step%.*} == the step by hand (cmp)" cmp "$h/$step" "$SCRATCH/job/comp/${step%.*}.$f.${step#*.}"
  done
  if [ $python = yes ]; then
    PYTHONPATH="$BIN/../python" /usr/bin/python3 "$SOURCE/samples/comp/holdout-defocus.py" \
      --prefix "$h/py" --frame $f --threads 1 render="$h/render.exr" set="$SCRATCH/set/frame.$f.exr"
    for step in held.exr comp.exr small.exr dof.exr final.png; do
      check "python: frame $f: ${step%.*} == the script by hand (cmp)" cmp "$h/py.$step" "$SCRATCH/job/comp/py.$f.$step"
      check "python: frame $f: ${step%.*} == the JSON step's (cmp)" cmp "$h/py.$step" "$h/$step"
    done
  fi
  check "comp: frame $f: the defocus changes the picture" bash -c "! cmp -s '$h/small.png' '$h/final.png'"
done
check "comp: the frames' finals differ" bash -c "! cmp -s '$SCRATCH/job/comp/final.0001.png' '$SCRATCH/job/comp/final.0002.png'"

# A frame whose element is missing: its comp fails with the tool's reason; put back, resume runs
# only that comp.
mv "$SCRATCH/set/frame.0002.exr" "$SCRATCH/set.0002.saved"
rc=0
"$tool" submit "$SCRATCH/fg.%04d.json" --frames 1-2 --tiles 2x1 --resolution $res -o "$SCRATCH/miss" \
  --comp "$SCRATCH/spec.json" --local --quiet > "$SCRATCH/miss.report" 2> "$SCRATCH/miss.err" || rc=$?
cat "$SCRATCH/miss.report"
check "missing element: exit 1, frame 2 FAILED at its comp" \
  bash -c "[ $rc = 1 ] && grep -q '^frame 0002: FAILED' '$SCRATCH/miss.report' && grep -q '^  comp: status [0-9]*: .*set/frame.0002.exr' '$SCRATCH/miss.report'"
"$tool" status "$SCRATCH/miss" > "$SCRATCH/miss.status" 2>&1 || true
check "missing element: status says resume would run frame 2's comp alone" \
  grep -qx "resume would render 0 tiles again and merge 0 frames, then comp 1 (0002)" "$SCRATCH/miss.status"
mv "$SCRATCH/set.0002.saved" "$SCRATCH/set/frame.0002.exr"
merged=$(stat -c '%i %.9Y' "$SCRATCH/miss/frame.0002.exr")
rc=0; "$tool" resume "$SCRATCH/miss" --quiet > "$SCRATCH/miss.resume" 2>&1 || rc=$?
check "missing element: resume exits 0" [ "$rc" = 0 ]
check "missing element: the merged frame untouched" [ "$(stat -c '%i %.9Y' "$SCRATCH/miss/frame.0002.exr")" = "$merged" ]
check "missing element: frame 2's final == by hand (cmp)" cmp "$SCRATCH/hand.0002/final.png" "$SCRATCH/miss/comp/final.0002.png"

# A python step whose script fails on frame 2 (until fixed): status names that comp, resume
# reruns it alone.
if [ $python = yes ]; then
  cat > "$SCRATCH/flaky.py" << 'PY'
import pathlib, sys
args = dict(a.split("=", 1) for a in sys.argv[1:] if "=" in a)
frame = sys.argv[sys.argv.index("--frame") + 1]
if frame == "0002" and not pathlib.Path(__file__).with_name("fixed").exists():
    sys.exit("flaky.py: frame 0002 is broken")
import libdeep
pathlib.Path(sys.argv[sys.argv.index("--prefix") + 1] + ".txt").write_text(
    str(libdeep.read(args["render"]).sample_count) + "\n")
PY
  printf '{"steps": [{"op": "python", "script": "flaky.py", "inputs": ["render"], "output": "n"}]}\n' > "$SCRATCH/flaky.json"
  rc=0
  "$tool" submit "$SCRATCH/fg.%04d.json" --frames 1-2 --tiles 1x1 --resolution $res -o "$SCRATCH/flaky" \
    --comp "$SCRATCH/flaky.json" --local --quiet > "$SCRATCH/flaky.report" 2> /dev/null || rc=$?
  cat "$SCRATCH/flaky.report"
  check "python: failing script: exit 1, frame 2 FAILED at its comp with the script's message" \
    bash -c "[ $rc = 1 ] && grep -q '^frame 0002: FAILED' '$SCRATCH/flaky.report' && grep -q '^  comp: status 1: .*flaky.py: frame 0002 is broken' '$SCRATCH/flaky.report'"
  "$tool" status "$SCRATCH/flaky" > "$SCRATCH/flaky.status" 2>&1 || true
  check "python: failing script: status says resume would run frame 2's comp alone" \
    grep -qx "resume would render 0 tiles again and merge 0 frames, then comp 1 (0002)" "$SCRATCH/flaky.status"
  touch "$SCRATCH/fixed"
  rc=0; "$tool" resume "$SCRATCH/flaky" --quiet > /dev/null 2>&1 || rc=$?
  check "python: failing script: resume exits 0 and writes frame 2's output" \
    bash -c "[ $rc = 0 ] && [ -s '$SCRATCH/flaky/comp/n.0002.txt' ] && [ -s '$SCRATCH/flaky/comp/n.0001.txt' ]"
fi

# The spec is checked before anything runs: one line naming the file and the problem.
bad() {  # bad WHAT PATTERN JSON
  printf '%s\n' "$3" > "$SCRATCH/bad.json"
  expect_error "spec: $1" "$SCRATCH/bad.json: $2" \
    "$tool" submit "$SCRATCH/fg.0001.json" --resolution $res -o "$SCRATCH/x" --comp "$SCRATCH/bad.json" --local
}
bad "not JSON" "not valid JSON" '{"steps": ['
bad "unknown op" 'steps\[0\].op: unknown op "blur"' '{"steps": [{"op": "blur", "input": "render", "output": "b"}]}'
bad "unknown element" 'steps\[0\].holdout: no element "set" before this step' '{"steps": [{"op": "holdout", "input": "render", "holdout": "set", "output": "h"}]}'
bad "flat into a deep step" 'steps\[1\].input: "f" is a flat image' '{"steps": [{"op": "flatten", "input": "render", "output": "f"}, {"op": "collapse", "input": "f", "output": "c"}]}'
bad "an output made twice" 'steps\[1\].output: "c" is already an element' '{"steps": [{"op": "collapse", "input": "render", "output": "c"}, {"op": "collapse", "input": "c", "output": "c"}]}'
bad "unknown key" 'steps\[0\].fstp: unknown key for defocus' '{"steps": [{"op": "defocus", "input": "render", "fstp": 2, "output": "d"}]}'
bad "bad number" 'steps\[0\].fstop: expected a positive number' '{"steps": [{"op": "defocus", "input": "render", "fstop": -2, "output": "d"}]}'
bad "python: a missing script" 'steps\[0\].script: .*none.py: no such file' '{"steps": [{"op": "python", "script": "none.py", "inputs": ["render"], "output": "n"}]}'
bad "no steps" 'steps: expected a list of at least one step' '{"elements": {}}'
expect_error "spec: missing file" "nothing.json: cannot open the comp spec" \
  "$tool" submit "$SCRATCH/fg.0001.json" -o "$SCRATCH/x" --comp "$SCRATCH/nothing.json" --local
check "spec errors left no job folder" [ ! -e "$SCRATCH/x" ]
finish
