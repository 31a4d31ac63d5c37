#!/usr/bin/env bash
# deepfarm's faults on a real one-node Slurm (tests/farm/slurm-cluster.sh): a tile whose renderer
# is killed while it runs fails its frame, `deepfarm resume --wait` renders only that tile and
# the frame is byte for byte the whole-frame render; the node is taken DOWN while tiles run, Slurm
# requeues them (deepfarm submits with --requeue), `deepfarm status` reports them as requeued (not
# failed), the node is resumed, and the job ends with every frame done and byte-identical.
#
#   tests/farm/test-slurm-faults.sh [BIN_DIR [SCRATCH]]
#
# Exit status 77 (skipped) when Slurm cannot be installed or started here (see slurm-cluster.sh).
# CTest runs it as tool.test_deepfarm_slurm_faults.
set -euo pipefail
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

python3 - "$here/samples/scenes/intersection.json" "$SCRATCH" << 'EOF'
import json, sys
scene = json.load(open(sys.argv[1]))
for frame in (1, 2):
    scene["objects"][2]["transform"]["translate"][0] = 0.5 + 0.3 * (frame - 1)
    json.dump(scene, open(f"{sys.argv[2]}/shot.{frame:04d}.json", "w"))
EOF
# Tiles that take a few seconds, so that one can be caught running.
res=320x180
for f in 0001 0002; do
  "$BIN/deeprender" "$SCRATCH/shot.$f.json" --resolution $res -o "$SCRATCH/whole.$f.exr" --quiet
done
job_state() { scontrol show job -o "$1" | grep -o 'JobState=[A-Z_]*' | sed 's/JobState=//' | sort | uniq -c | tr -s ' ' | tr '\n' ';'; }
# wait_for WHAT SECONDS CMD...: polls CMD every 0.1 s.
wait_for() {
  local what=$1 n=$(( $2 * 10 )); shift 2
  for _ in $(seq "$n"); do "$@" && return 0; sleep 0.1; done
  echo "timed out waiting for $what"; return 1
}
# The first tile of OUT that has started and not ended: its name (frame.NNNN.rRcC).
running_tile() {
  local run
  for run in "$1"/status/*.run; do
    [ -e "$run" ] || continue
    [ -e "${run%.run}.rc" ] || { basename "${run%.run}"; return 0; }
  done
  return 1
}
# The PID of the deeprender writing OUT/tiles/NAME.exr (this test's own process, by its path).
renderer_of() {
  local pid
  for pid in $(pgrep -x deeprender); do
    tr '\0' ' ' < "/proc/$pid/cmdline" 2> /dev/null | grep -qF -- "-o $1/tiles/$2.exr " && { echo "$pid"; return 0; }
  done
  return 1
}

# --- a killed renderer: the tile fails, resume renders only it ---------------------------------
t=$(now)
"$BIN/deepfarm" submit "$SCRATCH/shot.%04d.json" --frames 1-2 --tiles 2x2 --resolution $res \
  --mem 200M --time 5 -o "$SCRATCH/kill" --quiet 2> /dev/null
wait_for "a running tile" 60 running_tile "$SCRATCH/kill" > /dev/null
victim=$(running_tile "$SCRATCH/kill")
pid=""
wait_for "its deeprender" 10 renderer_of "$SCRATCH/kill" "$victim" > /dev/null && pid=$(renderer_of "$SCRATCH/kill" "$victim")
check "kill: caught $victim's deeprender running" [ -n "$pid" ]
[ -z "$pid" ] || kill -9 "$pid"
rc=0
"$BIN/deepfarm" status "$SCRATCH/kill" --wait > "$SCRATCH/kill.report" 2> "$SCRATCH/kill.err" || rc=$?
cat "$SCRATCH/kill.report" "$SCRATCH/kill.err"
tile=${victim##*.}
check "kill: the frame fails (exit 1)" [ "$rc" = 1 ]
check "kill: the report names the tile killed by signal 9" grep -q "^  tile $tile (crop [0-9,]*): killed by signal 9" "$SCRATCH/kill.report"
check "kill: resume would render that tile alone" grep -q "^resume would render 1 tile again (frame ${victim:6:4}: $tile) and merge 1 frame" "$SCRATCH/kill.report"
check "kill: no file under the killed tile's name (its temporary file is not the tile)" [ ! -e "$SCRATCH/kill/tiles/$victim.exr" ]
rc=0
"$BIN/deepfarm" resume "$SCRATCH/kill" --wait --quiet > "$SCRATCH/kill.resume" 2>&1 || rc=$?
cat "$SCRATCH/kill.resume"
check "kill: resume --wait exits 0" [ "$rc" = 0 ]
for f in 0001 0002; do
  check "kill: frame $f == the whole-frame render (cmp)" cmp "$SCRATCH/whole.$f.exr" "$SCRATCH/kill/frame.$f.exr"
done
check "kill: no temporary files left" no_temp_files "$SCRATCH/kill/tiles"
echo "kill and resume: $(since "$t") s"

# --- node down while tiles run: Slurm requeues them -------------------------------------------
t=$(now)
"$BIN/deepfarm" submit "$SCRATCH/shot.%04d.json" --frames 1-2 --tiles 2x2 --resolution $res \
  --mem 200M --time 5 -o "$SCRATCH/down" --quiet 2> /dev/null
wait_for "a running tile" 60 running_tile "$SCRATCH/down" > /dev/null
victim=$(running_tile "$SCRATCH/down")
t_down=$(date +%s)
scontrol update nodename="$node" state=down reason=deepfarm-test
requeued() { local r; r=$("$BIN/deepfarm" status "$SCRATCH/down" 2> /dev/null || true); grep -q "requeued by Slurm" <<< "$r"; }
wait_for "a requeued tile in the report" 30 requeued || true
rc=0; "$BIN/deepfarm" status "$SCRATCH/down" > "$SCRATCH/down.status" 2>&1 || rc=$?
cat "$SCRATCH/down.status"
check "down: status exits 3 (still to finish)" [ "$rc" = 3 ]
check "down: $victim reported requeued, not failed" \
  grep -q "^  tile ${victim##*.} (crop [0-9,]*): requeued by Slurm" "$SCRATCH/down.status"
check "down: nothing reported failed" bash -c "grep -q ' 0 failed, 2 to finish' '$SCRATCH/down.status' && ! grep -q 'ended without a status\|FAILED\|tiles done, [0-9]* failed' '$SCRATCH/down.status'"
array=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frames'][0]['array_job'])" "$SCRATCH/down/farm.json")
# ReturnToService=2 returns the node when its slurmd registers again (seconds here); resume it in
# case it has not. A requeued task is held until its BeginTime (Slurm's requeue delay): release
# the requeued tasks now rather than wait it out.
scontrol update nodename="$node" state=resume 2> /dev/null || true
for job in $(squeue -h -j "$array" -t pending -o '%i %r' | awk '$2 == "BeginTime" && $1 !~ /\[/ {print $1}'); do
  eligible=$(scontrol show job -o "$job" | grep -o 'EligibleTime=[^ ]*' | cut -d= -f2)
  echo "down: $job requeued, eligible again $(( $(date -d "$eligible" +%s) - t_down )) s after the node went down; released now"
  scontrol update jobid="$job" starttime=now
done
rc=0
"$BIN/deepfarm" status "$SCRATCH/down" --wait > "$SCRATCH/down.report" 2>&1 || rc=$?
cat "$SCRATCH/down.report"
check "down: the job ends with every frame done (exit 0)" [ "$rc" = 0 ]
for f in 0001 0002; do
  check "down: frame $f == the whole-frame render (cmp)" cmp "$SCRATCH/whole.$f.exr" "$SCRATCH/down/frame.$f.exr"
done
check "down: the done line counts the requeued tiles" grep -q "^frame ${victim:6:4}: done: .* ([0-9] tiles, [1-4] requeued," "$SCRATCH/down.report"
check "down: Slurm restarted the task (Restarts=1)" bash -c "scontrol show job -o '$array' | grep -q 'Restarts=1'"
check "down: all 8 tile tasks COMPLETED in the end" [ "$(job_state "$array")" = " 8 COMPLETED;" ]
echo "node down and back: $(since "$t") s"
check "no job left in the queue" [ -z "$(squeue -h -t pending,running)" ]
echo "test-slurm-faults: $(since "$t_start") s in all"
finish
