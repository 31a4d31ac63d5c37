#!/usr/bin/env bash
# deepfarm through a real Slurm: installs Slurm if it is missing (Debian packages, as root),
# starts a one-node cluster on 127.0.0.1 under a temporary folder (munged, slurmctld, slurmd),
# renders 2 frames x 4 tiles through job arrays and dependent merge jobs, checks with scontrol that
# every job COMPLETED and with cmp that each frame is byte for byte a whole-frame render on this
# machine, then runs a frame whose scene names a missing mesh and checks that its merge job FAILED
# and that deepfarm names the tiles and the reason. Every daemon it started is stopped by its PID.
#
#   tests/farm/test-slurm-farm.sh [BIN_DIR [SCRATCH]]   (default build/bin and a temporary folder)
#   tests/farm/test-slurm-farm.sh --measure [BIN_DIR]   per-task overhead and tile grids, no checks
#
# Exit status 77 (skipped) when Slurm cannot be installed or started here: not root, no apt-get,
# no network, ports 6817/6818 taken; DEEP_SLURM_INSTALL=0 skips instead of installing.
# CTest runs it as tool.test_deepfarm_slurm.
set -euo pipefail
measure=0
if [ "${1:-}" = --measure ]; then measure=1; shift; fi
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$(cd "${1:-$here/build/bin}" && pwd)
SCRATCH=${2:-$(mktemp -d /tmp/deepfarm-test.XXXXXX)}
set -- "$BIN" "" "$SCRATCH"
source "$here/tests/tools/lib.sh"
skip() { echo "SKIP: $*"; exit 77; }
now() { date +%s.%N; }
since() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.2f}')" "$1" "$(now)"; }
t_start=$(now)

source "$here/tests/farm/slurm-cluster.sh"

# Frames: the intersection scene with the sphere moving 0.3 to the right each frame; the failing
# frame also names a mesh file that does not exist.
python3 - "$here/samples/scenes/intersection.json" "$SCRATCH" << 'EOF'
import json, sys
scene = json.load(open(sys.argv[1]))
for frame in (1, 2):
    scene["objects"][2]["transform"]["translate"][0] = 0.5 + 0.3 * (frame - 1)
    json.dump(scene, open(f"{sys.argv[2]}/shot.{frame:04d}.json", "w"))
scene["objects"].append({"type": "mesh", "file": "gone.obj"})
json.dump(scene, open(f"{sys.argv[2]}/broken.json", "w"))
EOF
res=96x54
job_state() { scontrol show job -o "$1" | grep -o 'JobState=[A-Z_]*' | sed 's/JobState=//' | sort | uniq -c | tr -s ' ' | tr '\n' ';'; }
json_jobs() { python3 -c "import json,sys; p=json.load(open(sys.argv[1])); print(' '.join(sorted({f[k] for f in p['frames'] for k in sys.argv[2:]})))" "$@"; }

if [ "$measure" = 1 ]; then
  # Per-task overhead. Slurm's: empty tasks through an array, makespan x CPUs / tasks.
  # deeprender's: a one-pixel crop (scene setup and start-up, paid by every tile). Then a
  # 320x180 frame as 1x1, 2x2 and 4x4 tiles through deepfarm, locally and through Slurm.
  printf '#!/bin/bash\ntrue\n' > "$SCRATCH/true.sh"
  for n in 8 32; do
    t=$(now)
    j=$(sbatch --parsable --array=0-$((n - 1)) --cpus-per-task=1 --mem=10M -o /dev/null "$SCRATCH/true.sh")
    while squeue -h -j "$j" | grep -q .; do sleep 0.05; done
    s=$(since "$t")
    echo "measure: $n empty array tasks on $(nproc) CPUs: $s s, $(python3 -c "print(f'{$s * $(nproc) / $n:.2f}')") s a task"
  done
  TIMEFORMAT='%R s wall, %U s user + %S s system'
  for i in 1 2 3; do
    echo -n "measure: deeprender of one pixel (the start-up and scene setup every tile pays): "
    { time "$BIN/deeprender" "$SCRATCH/shot.0001.json" --resolution 320x180 --crop 0,0,0,0 --threads 1 \
        -o "$SCRATCH/pixel.exr" --quiet --force; } 2>&1
  done
  echo -n "measure: deeprender of the whole 320x180 frame, one thread: "
  { time "$BIN/deeprender" "$SCRATCH/shot.0001.json" --resolution 320x180 --threads 1 \
      -o "$SCRATCH/frame.exr" --quiet --force; } 2>&1
  for grid in 1x1 2x2 4x4; do
    for mode in local slurm; do
      flag=(); [ "$mode" = local ] && flag=(--local)
      t=$(now)
      "$BIN/deepfarm" submit "$SCRATCH/shot.0001.json" --resolution 320x180 --tiles $grid --mem 300M \
        -o "$SCRATCH/m.$grid.$mode" --wait --quiet "${flag[@]}" > /dev/null
      echo "measure: 320x180 frame, $grid tiles, $mode: $(since "$t") s wall;" \
        "$("$BIN/deepfarm" status "$SCRATCH/m.$grid.$mode" | head -n 1 | sed 's/.*(//; s/)//')"
    done
  done
  uptime
  exit 0
fi

# Reference: each frame rendered whole on this machine.
for f in 0001 0002; do
  "$BIN/deeprender" "$SCRATCH/shot.$f.json" --resolution $res -o "$SCRATCH/whole.$f.exr" --quiet
done

# --- 2 frames x 4 tiles through job arrays ----------------------------------------------------
t=$(now)
rc=0
"$BIN/deepfarm" submit "$SCRATCH/shot.%04d.json" --frames 1-2 --tiles 2x2 --resolution $res \
  --mem 200M --time 5 -o "$SCRATCH/farm" --wait --quiet > "$SCRATCH/farm.report" 2> "$SCRATCH/farm.err" || rc=$?
echo "farm: 2 frames x 4 tiles submitted and finished in $(since "$t") s"
cat "$SCRATCH/farm.report" "$SCRATCH/farm.err"
check "farm: --wait exits 0" [ "$rc" = 0 ]
for f in 0001 0002; do
  check "farm: frame $f == the whole-frame render (cmp)" cmp "$SCRATCH/whole.$f.exr" "$SCRATCH/farm/frame.$f.exr"
done
arrays=$(json_jobs "$SCRATCH/farm/farm.json" array_job)
merges=$(json_jobs "$SCRATCH/farm/farm.json" merge_job)
for j in $arrays; do
  check "farm: array $j: all 8 tasks COMPLETED" [ "$(job_state "$j")" = " 8 COMPLETED;" ]
done
for j in $merges; do
  check "farm: merge job $j COMPLETED" [ "$(job_state "$j")" = " 1 COMPLETED;" ]
done
check "farm: two merge jobs" [ "$(wc -w <<< "$merges")" = 2 ]
# The dependency: each merge started after the last of its frame's tiles ended (status files).
after_tiles() {
  python3 - "$1" << 'EOF'
import glob, sys
for frame in ("0001", "0002"):
    ends = [float(open(f).read().split()[2]) for f in glob.glob(f"{sys.argv[1]}/status/frame.{frame}.r*.rc")]
    merge_start = float(open(f"{sys.argv[1]}/status/frame.{frame}.merge.rc").read().split()[1])
    if len(ends) != 4 or merge_start < max(ends): sys.exit(1)
EOF
}
check "farm: each merge ran after its four tiles" after_tiles "$SCRATCH/farm"
check "farm: status reports both frames done" grep -q "2 of 2 frames done" <<< "$("$BIN/deepfarm" status "$SCRATCH/farm")"
check "farm: a log a tile" [ "$(ls "$SCRATCH/farm/logs/" | grep -c '^frame\.000[12]\.r[01]c[01]\.log$')" = 8 ]

# --- comp steps as a job array after the merges (samples/comp/holdout-defocus.json) -----------
# The set element of frame N is the other frame's whole render.
mkdir -p "$SCRATCH/compjob/set"
cp "$here/samples/comp/holdout-defocus.json" "$SCRATCH/compjob/spec.json"
cp "$SCRATCH/whole.0002.exr" "$SCRATCH/compjob/set/frame.0001.exr"
cp "$SCRATCH/whole.0001.exr" "$SCRATCH/compjob/set/frame.0002.exr"
# With the build's Python module, the same comp array also runs samples/comp/holdout-defocus.py.
python=no
if [ -d "$BIN/../python/libdeep" ] && /usr/bin/python3 -c "import OpenImageIO" 2> /dev/null; then
  python=yes
  export DEEPFARM_PYTHON=/usr/bin/python3
  /usr/bin/python3 - "$SCRATCH/compjob/spec.json" "$here/samples/comp/holdout-defocus.py" << 'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
spec["steps"].append({"op": "python", "script": sys.argv[2], "inputs": ["render", "set"],
                      "output": "py"})
json.dump(spec, open(sys.argv[1], "w"))
PY
else
  echo "skip: the python comp step (no $BIN/../python/libdeep, or no OpenImageIO)"
fi
t=$(now)
rc=0
"$BIN/deepfarm" submit "$SCRATCH/shot.%04d.json" --frames 1-2 --tiles 2x1 --resolution $res \
  --mem 200M --time 5 -o "$SCRATCH/compjob/out" --comp "$SCRATCH/compjob/spec.json" --wait --quiet \
  > "$SCRATCH/comp.report" 2>&1 || rc=$?
echo "comp: 2 frames x 2 tiles, merges and a comp array in $(since "$t") s"
cat "$SCRATCH/comp.report"
check "comp: --wait exits 0" [ "$rc" = 0 ]
read -r comp_array comp_n <<< "$(python3 -c "import json,sys; f=json.load(open(sys.argv[1]))['frames']; print(' '.join(sorted({x['comp_job'] for x in f})), len(f))" "$SCRATCH/compjob/out/farm.json")"
check "comp: one comp array, both tasks COMPLETED" [ "$(job_state "$comp_array")" = " 2 COMPLETED;" ]
check "comp: each comp ran after its frame's merge" python3 -c "
import sys
d = sys.argv[1] + '/status/'
for f in ('0001', '0002'):
    merged = float(open(d + f'frame.{f}.merge.rc').read().split()[2])
    comp = float(open(d + f'frame.{f}.comp.rc').read().split()[1])
    if comp < merged: sys.exit(1)" "$SCRATCH/compjob/out"
for f in 0001 0002; do
  h=$SCRATCH/compjob/hand.$f set=$SCRATCH/compjob/set/frame.$f.exr
  mkdir -p "$h"
  "$BIN/exrdeepholdout" "$SCRATCH/whole.$f.exr" "$set" -o "$h/held.exr" --quiet
  "$BIN/exrdeepmerge" "$h/held.exr" "$set" -o "$h/comp.exr" --quiet
  "$BIN/exrdeepcollapse" "$h/comp.exr" -o "$h/small.exr" --preset recommended > /dev/null 2>&1
  "$BIN/exrdeepdefocus" "$h/small.exr" -o "$h/dof.exr" --deep --focal-length 50 --fstop 2.8 --focus-distance 6 --quiet
  "$BIN/exrdeepflatten" "$h/dof.exr" -o "$h/final.png" > /dev/null 2>&1
  for step in held.exr comp.exr small.exr dof.exr final.png; do
    check "comp: frame $f: ${step%.*} == the step by hand (cmp)" cmp "$h/$step" "$SCRATCH/compjob/out/comp/${step%.*}.$f.${step#*.}"
  done
  if [ $python = yes ]; then
    PYTHONPATH="$BIN/../python" /usr/bin/python3 "$here/samples/comp/holdout-defocus.py" \
      --prefix "$h/py" --frame $f --threads 1 render="$SCRATCH/whole.$f.exr" set="$set"
    for step in held.exr comp.exr small.exr dof.exr final.png; do
      check "comp: frame $f: python ${step%.*} == the script by hand and the JSON step's (cmp)" \
        bash -c "cmp '$h/py.$step' '$SCRATCH/compjob/out/comp/py.$f.$step' && cmp '$h/py.$step' '$h/$step'"
    done
  fi
done

# --- a frame whose scene names a missing mesh: its tiles fail, its merge job fails ------------
# Submitted without --wait; `deepfarm status --wait` follows it.
t=$(now)
rc=0
"$BIN/deepfarm" submit "$SCRATCH/shot.0001.json" "$SCRATCH/broken.json" --tiles 2x2 --resolution $res \
  --mem 200M --time 5 -o "$SCRATCH/fail" > /dev/null 2> "$SCRATCH/submit.err" || rc=$?
check "fail: submit exits 0 and names the jobs" \
  bash -c "[ $rc = 0 ] && grep -q 'submitted 8 tile tasks (array [0-9]*) and 2 merge jobs' '$SCRATCH/submit.err'"
rc=0
"$BIN/deepfarm" status "$SCRATCH/fail" --wait > "$SCRATCH/fail.report" 2> "$SCRATCH/fail.err" || rc=$?
echo "failing frame: submitted and reported in $(since "$t") s"
cat "$SCRATCH/fail.report" "$SCRATCH/fail.err"
check "fail: status --wait exits 1" [ "$rc" = 1 ]
check "fail: one error line" [ "$(wc -l < "$SCRATCH/fail.err")" = 1 ]
check "fail: the error names frame 2, a tile and the missing mesh" \
  grep -q "frame 0002: tile r0c0 (crop 0,0,47,26): status 1: deeprender: .*broken.json: objects\[3\].file: mesh file not found" "$SCRATCH/fail.err"
check "fail: the report names all four tiles of frame 2" [ "$(grep -c "^  tile r[01]c[01] .*mesh file not found" "$SCRATCH/fail.report")" = 4 ]
check "fail: frame 1 is done" grep -q "^frame 0001: done" "$SCRATCH/fail.report"
check "fail: frame 1 == the whole-frame render" cmp "$SCRATCH/whole.0001.exr" "$SCRATCH/fail/frame.0001.exr"
check "fail: no frame 2 output" [ ! -e "$SCRATCH/fail/frame.0002.exr" ]
read -r merge1 merge2 <<< "$(python3 -c "import json,sys; print(' '.join(f['merge_job'] for f in json.load(open(sys.argv[1]))['frames']))" "$SCRATCH/fail/farm.json")"
array=$(json_jobs "$SCRATCH/fail/farm.json" array_job)
check "fail: frame 1's merge job COMPLETED" [ "$(job_state "$merge1")" = " 1 COMPLETED;" ]
check "fail: frame 2's merge job FAILED (not pending)" [ "$(job_state "$merge2")" = " 1 FAILED;" ]
check "fail: 4 tile tasks COMPLETED, 4 FAILED" [ "$(job_state "$array")" = " 4 COMPLETED; 4 FAILED;" ]
check "fail: the merge log names the tile" grep -q "tile r1c1 (crop 48,27,95,53) failed with status 1: .*mesh file not found" "$SCRATCH/fail/logs/frame.0002.merge.log"
rc=0; "$BIN/deepfarm" status "$SCRATCH/fail" > "$SCRATCH/status.out" 2>&1 || rc=$?
check "fail: deepfarm status exits 1 and names the tiles" \
  bash -c "[ $rc = 1 ] && grep -q 'frame 0002: FAILED' '$SCRATCH/status.out' && grep -q 'tile r0c1 (crop 48,0,95,26): status 1' '$SCRATCH/status.out'"

# --- resume: the mesh is put back; only frame 2's tiles and merge run again --------------------
keep=("$SCRATCH/fail/frame.0001.exr" "$SCRATCH/fail/tiles/frame.0001."r{0,1}c{0,1}.exr "$SCRATCH/fail/status/frame.0001.merge.rc")
stat -c '%n %i %.9Y' "${keep[@]}" > "$SCRATCH/kept.before"
rc=0; "$BIN/deepfarm" status "$SCRATCH/fail" > "$SCRATCH/status.out" 2>&1 || rc=$?
check "resume: status says what resume would do" \
  grep -qx "resume would render 4 tiles again (frame 0002: r0c0 r0c1 r1c0 r1c1) and merge 1 frame (0002)" "$SCRATCH/status.out"
printf 'v -1.5 0.2 1\nv 0.5 0.2 1.5\nv -0.5 1.6 1.2\nf 1 2 3\n' > "$SCRATCH/gone.obj"
"$BIN/deeprender" "$SCRATCH/broken.json" --resolution $res -o "$SCRATCH/fixed.exr" --quiet
check "resume: the mesh changes the frame" bash -c "! cmp -s '$SCRATCH/fixed.exr' '$SCRATCH/whole.0001.exr'"
sleep 1.1
t=$(now)
rc=0
"$BIN/deepfarm" resume "$SCRATCH/fail" --wait --quiet > "$SCRATCH/resume.report" 2> "$SCRATCH/resume.err" || rc=$?
echo "resume: 4 tiles and a merge resubmitted and finished in $(since "$t") s"
cat "$SCRATCH/resume.report" "$SCRATCH/resume.err"
check "resume: exit 0, both frames done" bash -c "[ $rc = 0 ] && grep -q '^2 of 2 frames done, 0 failed' '$SCRATCH/resume.report'"
check "resume: frame 2 == the whole-frame render of the fixed scene (cmp)" cmp "$SCRATCH/fixed.exr" "$SCRATCH/fail/frame.0002.exr"
check "resume: frame 1 == the whole-frame render (cmp)" cmp "$SCRATCH/whole.0001.exr" "$SCRATCH/fail/frame.0001.exr"
stat -c '%n %i %.9Y' "${keep[@]}" > "$SCRATCH/kept.after"
check "resume: frame 1 and its tiles untouched (inode, mtime)" cmp "$SCRATCH/kept.before" "$SCRATCH/kept.after"
read -r rarray rmerge <<< "$(python3 -c "import json,sys; f=json.load(open(sys.argv[1]))['frames']; print(' '.join(sorted({t.get('array_job', '') for t in f[1]['tiles']})), f[1]['merge_job'])" "$SCRATCH/fail/farm.json")"
check "resume: a new array of frame 2's 4 tiles, all COMPLETED" bash -c "[ '$rarray' != '$array' ] && [ '$(job_state "$rarray")' = ' 4 COMPLETED;' ]"
check "resume: a new merge job for frame 2, COMPLETED" bash -c "[ '$rmerge' != '$merge2' ] && [ '$(job_state "$rmerge")' = ' 1 COMPLETED;' ]"
check "resume: frame 1's tiles not resubmitted" \
  [ "$(python3 -c "import json,sys; print(sum('array_job' in t for t in json.load(open(sys.argv[1]))['frames'][0]['tiles']))" "$SCRATCH/fail/farm.json")" = 0 ]
check "resume: the task list names frame 2's tasks" [ "$(tr '\n' ' ' < "$SCRATCH/fail/resume/round.1.tasks")" = "4 5 6 7 " ]
check "no job left in the queue" [ -z "$(squeue -h -t pending,running)" ]
echo "test-slurm-farm: $(since "$t_start") s in all"
finish
