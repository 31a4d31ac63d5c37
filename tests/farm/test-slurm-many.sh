#!/usr/bin/env bash
# Many small frames through a real one-node Slurm (tests/farm/slurm-cluster.sh) whose
# MaxArraySize is 16: FRAMES frames x 4 tiles of a tiny 16x8 scene are split into arrays of 4
# whole frames, each merge depends on tasks of its own array, --max-running 1 lets one task an
# array run at a time (checked from the status files' times), and `deepfarm status` reports the
# whole job; every frame is cmp-equal to its whole-frame render.
#
#   tests/farm/test-slurm-many.sh [BIN_DIR [SCRATCH [FRAMES]]]   (default 10 frames; CTest's)
#   scripts/farm-many-frames.sh runs it with 100 frames and prints the figures.
#
# Exit status 77 (skipped) when Slurm cannot be installed or started here.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$(cd "${1:-$here/build/bin}" && pwd)
SCRATCH=${2:-$(mktemp -d /tmp/deepfarm-test.XXXXXX)}
FRAMES=${3:-10}
set -- "$BIN" "" "$SCRATCH"
source "$here/tests/tools/lib.sh"
skip() { echo "SKIP: $*"; exit 77; }
now() { date +%s.%N; }
since() { python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.2f}')" "$1" "$(now)"; }
t_start=$(now)

# MinJobAge: the controller keeps finished jobs an hour, so that scontrol can still check the first
# arrays at the end of a long run (300 s by default).
SLURM_CONF_EXTRA=$'MaxArraySize=16\nMinJobAge=3600'
source "$here/tests/farm/slurm-cluster.sh"
check "the cluster's MaxArraySize is 16" bash -c "scontrol show config | grep -q '^MaxArraySize *= 16$'"

python3 - "$here/samples/scenes/intersection.json" "$SCRATCH" "$FRAMES" << 'PY'
import json, sys
scene = json.load(open(sys.argv[1]))
scene["camera"]["resolution"] = [16, 8]
for frame in range(1, int(sys.argv[3]) + 1):
    scene["objects"][2]["transform"]["translate"][0] = -1.5 + 3.0 * frame / int(sys.argv[3])
    json.dump(scene, open(f"{sys.argv[2]}/tiny.{frame:04d}.json", "w"))
PY

t=$(now)
rc=0
"$BIN/deepfarm" submit "$SCRATCH/tiny.%04d.json" --frames 1-"$FRAMES" --tiles 2x2 --max-running 1 \
  --mem 100M --time 5 -o "$SCRATCH/many" --wait --quiet > "$SCRATCH/many.report" 2> "$SCRATCH/many.err" || rc=$?
farm_time=$(since "$t")
tail -n 3 "$SCRATCH/many.report"
cat "$SCRATCH/many.err"
echo "many: $FRAMES frames x 4 tiles ($(( FRAMES * 4 )) tile tasks, $FRAMES merges) in $farm_time s"
check "many: --wait exits 0" [ "$rc" = 0 ]
check "many: the report has every frame done" grep -q "^$FRAMES of $FRAMES frames done, 0 failed, 0 to finish" "$SCRATCH/many.report"
rc=0; "$BIN/deepfarm" status "$SCRATCH/many" > "$SCRATCH/status.out" 2>&1 || rc=$?
check "many: status over the whole job: exit 0, a done line a frame" \
  bash -c "[ $rc = 0 ] && [ \$(grep -c '^frame [0-9]*: done' '$SCRATCH/status.out') = $FRAMES ]"
arrays=$(python3 -c "import json,sys; print(len({f['array_job'] for f in json.load(open(sys.argv[1]))['frames']}))" "$SCRATCH/many/farm.json")
check "many: split into $(( (FRAMES + 3) / 4 )) arrays of at most 4 frames" [ "$arrays" = $(( (FRAMES + 3) / 4 )) ]
check "many: every array at most 16 tasks, all COMPLETED; merges all COMPLETED" python3 - "$SCRATCH/many/farm.json" << 'PY'
import json, subprocess, sys, collections
plan = json.load(open(sys.argv[1]))
def states(job):
    out = subprocess.run(["scontrol", "show", "job", "-o", job], capture_output=True, text=True).stdout
    return [w.split("=")[1] for line in out.splitlines() for w in line.split() if w.startswith("JobState=")]
per_array = collections.Counter(f["array_job"] for f in plan["frames"])
for job, frames in per_array.items():
    s = states(job)
    if len(s) != 4 * frames or len(s) > 16 or set(s) != {"COMPLETED"}: sys.exit(f"array {job}: {s}")
for f in plan["frames"]:
    if states(f["merge_job"]) != ["COMPLETED"]: sys.exit(f"merge {f['merge_job']}")
PY
check "many: each merge after its own tiles, across arrays; one task an array at a time" python3 - "$SCRATCH/many" << 'PY'
import json, sys, collections
out = sys.argv[1]
plan = json.load(open(out + "/farm.json"))
runs = collections.defaultdict(list)
for f in plan["frames"]:
    ends = []
    for t in f["tiles"]:
        rc, start, end = open(f"{out}/status/frame.{f['label']}.{t['name']}.rc").read().split()[:3]
        runs[f["array_job"]].append((float(start), float(end)))
        ends.append(float(end))
    merge_start = float(open(f"{out}/status/frame.{f['label']}.merge.rc").read().split()[1])
    if merge_start < max(ends): sys.exit(f"frame {f['label']}: merged before its tiles ended")
for job, r in runs.items():
    r.sort()
    for a, b in zip(r, r[1:]):
        if b[0] < a[1] - 0.01: sys.exit(f"array {job}: two tasks at once")
concurrent = any(a[0] < b[1] and b[0] < a[1] for j1, r1 in runs.items() for j2, r2 in runs.items() if j1 < j2 for a in r1 for b in r2)
print("tasks of different arrays ran at the same time:", concurrent)
PY
t=$(now)
bad=0
for n in $(seq 1 "$FRAMES"); do
  f=$(printf %04d "$n")
  "$BIN/deeprender" "$SCRATCH/tiny.$f.json" -o "$SCRATCH/whole.exr" --quiet --force
  cmp -s "$SCRATCH/whole.exr" "$SCRATCH/many/frame.$f.exr" || { bad=1; echo "frame $f differs"; }
done
check "many: all $FRAMES frames == their whole-frame renders (cmp)" [ "$bad" = 0 ]
echo "many: $FRAMES reference renders in $(since "$t") s"
check "no job left in the queue" [ -z "$(squeue -h -t pending,running)" ]
echo "test-slurm-many: $(since "$t_start") s in all (the farm run $farm_time s)"
finish
