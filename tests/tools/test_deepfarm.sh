#!/usr/bin/env bash
# deepfarm --local as a process: 2 frames x 4 tiles equal the whole-frame renders byte for byte,
# uneven grids, frame numbering and names, the optional collapse and flatten, a frame with a
# missing mesh failing with the tile named, `deepfarm status`, and every way it must refuse.
# The same job through Slurm is tests/farm/test-slurm-farm.sh (ctest tool.test_deepfarm_slurm).
source "$(dirname "$0")/lib.sh"
tool="$BIN/deepfarm"
res=96x54

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help lists submit and status" grep -q "submit" <<< "$out"
out=$("$tool" submit --help)
check "submit --help shows an example" grep -q "Example:" <<< "$out"
check "submit --help lists --tiles" grep -q -- --tiles <<< "$out"
check "submit --help lists --local" grep -q -- --local <<< "$out"
check "--version" "$tool" --version

# Two frames: the intersection scene with the sphere moved 0.3 to the right in frame 2; a third
# scene names a mesh that does not exist.
python3 - "$SOURCE/samples/scenes/intersection.json" "$SCRATCH" << 'EOF'
import json, sys
scene = json.load(open(sys.argv[1]))
for frame in (1, 2):
    scene["objects"][2]["transform"]["translate"][0] = 0.5 + 0.3 * (frame - 1)
    json.dump(scene, open(f"{sys.argv[2]}/shot.{frame:04d}.json", "w"))
scene["objects"].append({"type": "mesh", "file": "gone.obj"})
json.dump(scene, open(f"{sys.argv[2]}/broken.json", "w"))
EOF
for f in 0001 0002; do
  "$BIN/deeprender" "$SCRATCH/shot.$f.json" --resolution $res -o "$SCRATCH/whole.$f.exr" --quiet
done
check "the two frames differ" bash -c "! cmp -s '$SCRATCH/whole.0001.exr' '$SCRATCH/whole.0002.exr'"

# 4 tiles x 2 frames from a printf pattern: each frame is the whole render, byte for byte.
"$tool" submit "$SCRATCH/shot.%04d.json" --frames 1-2 --tiles 2x2 --resolution $res -o "$SCRATCH/farm" \
  --local --quiet > "$SCRATCH/farm.report"
cat "$SCRATCH/farm.report"
for f in 0001 0002; do
  check "2x2: frame $f == whole-frame render (cmp)" cmp "$SCRATCH/whole.$f.exr" "$SCRATCH/farm/frame.$f.exr"
done
check "2x2: report says both frames done" grep -q "^2 of 2 frames done, 0 failed" "$SCRATCH/farm.report"
check "2x2: tiles named frame.F.rRcC.exr" [ "$(ls "$SCRATCH/farm/tiles" | grep -c '^frame\.000[12]\.r[01]c[01]\.exr$')" = 8 ]
check "2x2: a log a tile" [ "$(ls "$SCRATCH/farm/logs" | grep -c '^frame\.000[12]\.r[01]c[01]\.log$')" = 8 ]
check "2x2: tile r1c1's data window is its crop" \
  grep -q "(48 27) - (95 53)" <<< "$("$BIN/exrdeepinfo" "$SCRATCH/farm/tiles/frame.0001.r1c1.exr")"
check "2x2: scripts for Slurm written" bash -c "[ -x '$SCRATCH/farm/scripts/tile.sh' ] && [ -x '$SCRATCH/farm/scripts/merge.sh' ]"
check "2x2: tasks.tsv has 8 tasks" [ "$(wc -l < "$SCRATCH/farm/tasks.tsv")" = 8 ]
rc=0; "$tool" status "$SCRATCH/farm" > "$SCRATCH/status.txt" || rc=$?
check "status: exit 0 when every frame is done" [ "$rc" = 0 ]
check "status: names the frame file" grep -q "frame 0002: done: $SCRATCH/farm/frame.0002.exr (4 tiles" "$SCRATCH/status.txt"

# An uneven grid (97 = 32 + 32 + 33 columns, 55 = 27 + 28 rows), numbered by --frames.
"$tool" submit "$SCRATCH/shot.0002.json" --frames 7 --tiles 3x2 --resolution 97x55 -o "$SCRATCH/uneven" \
  --local --quiet --threads 1 > /dev/null
"$BIN/deeprender" "$SCRATCH/shot.0002.json" --resolution 97x55 -o "$SCRATCH/whole97.exr" --quiet
check "3x2 on 97x55: frame 7 == whole render (cmp)" cmp "$SCRATCH/whole97.exr" "$SCRATCH/uneven/frame.0007.exr"
check "3x2: the last tile is 33 x 28" grep -q "r1c2	64,27,96,54" "$SCRATCH/uneven/tasks.tsv"

# The frame's own resolution (no --resolution), then the finishing steps.
python3 -c "import json,sys; s=json.load(open(sys.argv[1])); s['camera']['resolution']=[40,24]; json.dump(s,open(sys.argv[2],'w'))" \
  "$SCRATCH/shot.0001.json" "$SCRATCH/small.json"
"$tool" submit "$SCRATCH/small.json" --tiles 2x3 -o "$SCRATCH/finish" --collapse recommended --flatten png \
  --local --quiet > /dev/null
"$BIN/deeprender" "$SCRATCH/small.json" -o "$SCRATCH/small.exr" --quiet
"$BIN/exrdeepcollapse" "$SCRATCH/small.exr" -o "$SCRATCH/small.collapsed.exr" --preset recommended > /dev/null 2>&1
"$BIN/exrdeepflatten" "$SCRATCH/small.collapsed.exr" -o "$SCRATCH/small.png"
check "scene resolution: frame == whole render (cmp)" cmp "$SCRATCH/small.exr" "$SCRATCH/finish/frame.0001.exr"
check "--collapse: == exrdeepcollapse of the whole render (cmp)" cmp "$SCRATCH/small.collapsed.exr" "$SCRATCH/finish/frame.0001.collapsed.exr"
check "--flatten png: == exrdeepflatten of it (cmp)" cmp "$SCRATCH/small.png" "$SCRATCH/finish/frame.0001.png"

# A frame whose scene names a missing mesh: every tile of it fails, its merge fails, frame 1 is done.
rc=0
"$tool" submit "$SCRATCH/shot.0001.json" "$SCRATCH/broken.json" --tiles 2x2 --resolution $res \
  -o "$SCRATCH/fail" --local --quiet > "$SCRATCH/fail.report" 2> "$SCRATCH/fail.err" || rc=$?
cat "$SCRATCH/fail.report" "$SCRATCH/fail.err"
check "failed tile: exit status 1" [ "$rc" = 1 ]
check "failed tile: one error line" [ "$(wc -l < "$SCRATCH/fail.err")" = 1 ]
check "failed tile: the error names frame, tile, crop and the missing mesh" \
  grep -q "^deepfarm: $SCRATCH/fail: 1 of 2 frames failed; frame 0002: tile r0c0 (crop 0,0,47,26): status 1: deeprender: .*broken.json: objects\[3\].file: mesh file not found" "$SCRATCH/fail.err"
check "failed tile: the report lists the four tiles and their logs" \
  [ "$(grep -c "^  tile r[01]c[01] .*mesh file not found.*(log $SCRATCH/fail/logs/frame.0002.r[01]c[01].log)" "$SCRATCH/fail.report")" = 4 ]
check "failed tile: frame 1 done and identical" cmp "$SCRATCH/whole.0001.exr" "$SCRATCH/fail/frame.0001.exr"
check "failed tile: no frame 2" [ ! -e "$SCRATCH/fail/frame.0002.exr" ]
check "failed tile: the merge log names each tile" \
  [ "$(grep -c "frame 0002: tile r[01]c[01] (crop .*) failed with status 1" "$SCRATCH/fail/logs/frame.0002.merge.log")" = 4 ]
rc=0; "$tool" status "$SCRATCH/fail" > "$SCRATCH/status.txt" 2>&1 || rc=$?
check "status of the failed job: exit 1, frame 2 FAILED" bash -c "[ $rc = 1 ] && grep -q '^frame 0002: FAILED' '$SCRATCH/status.txt'"

# A frame that has not finished: status says so and exits 3.
cp -r "$SCRATCH/farm" "$SCRATCH/partial"
sed -i "s|$SCRATCH/farm|$SCRATCH/partial|" "$SCRATCH/partial/farm.json"
rm "$SCRATCH/partial/status/frame.0002.merge.rc" "$SCRATCH/partial/status/frame.0002.r1c0.rc"
rc=0; "$tool" status "$SCRATCH/partial" > "$SCRATCH/status.txt" || rc=$?
check "status of an unfinished job: exit 3" [ "$rc" = 3 ]
check "status: frame 2 running, 3 of 4 tiles" grep -q "^frame 0002: running: 3 of 4 tiles done" "$SCRATCH/status.txt"

# --force replaces a finished job; the result is the same.
"$tool" submit "$SCRATCH/shot.%04d.json" --frames 2-2 --tiles 4x1 --resolution $res -o "$SCRATCH/farm" \
  --local --quiet --force > /dev/null
check "--force: 4x1 re-run == whole render (cmp)" cmp "$SCRATCH/whole.0002.exr" "$SCRATCH/farm/frame.0002.exr"
check "--force: the old job's tiles are gone" [ "$(ls "$SCRATCH/farm/tiles")" = "$(printf 'frame.0002.r0c%d.exr\n' 0 1 2 3)" ]

# Refusals: one line, exit 1.
expect_error "existing job without --force" "already holds a deepfarm job" \
  "$tool" submit "$SCRATCH/shot.0001.json" -o "$SCRATCH/farm" --local
mkdir -p "$SCRATCH/taken" && touch "$SCRATCH/taken/frame.0001.exr"
expect_error "existing frame output" "taken/frame.0001.exr: already exists" \
  "$tool" submit "$SCRATCH/shot.0001.json" -o "$SCRATCH/taken" --local
expect_error "pattern without --frames" "needs --frames" "$tool" submit "$SCRATCH/shot.%04d.json" -o "$SCRATCH/x" --local
expect_error "pattern with a missing frame" "shot.0003.json: scene not found (frame 3)" \
  "$tool" submit "$SCRATCH/shot.%04d.json" --frames 1-3 -o "$SCRATCH/x" --local
expect_error "bad pattern" "takes one %d" "$tool" submit "$SCRATCH/shot.%s.json" --frames 1-2 -o "$SCRATCH/x" --local
expect_error "--frames count differs from the scene list" "names 3 frames but 2 scene files" \
  "$tool" submit "$SCRATCH/shot.0001.json" "$SCRATCH/shot.0002.json" --frames 1-3 -o "$SCRATCH/x" --local
expect_error "bad --frames" "expected FIRST-LAST" "$tool" submit "$SCRATCH/shot.0001.json" --frames 3-x -o "$SCRATCH/x" --local
expect_error "bad --tiles" "expected COLUMNSxROWS" "$tool" submit "$SCRATCH/shot.0001.json" --tiles 2 -o "$SCRATCH/x" --local
expect_error "grid larger than the frame" "does not fit a 8x8 frame" \
  "$tool" submit "$SCRATCH/shot.0001.json" --resolution 8x8 --tiles 9x1 -o "$SCRATCH/x" --local
expect_error "--render-args may not set the crop" "--crop is set by deepfarm" \
  "$tool" submit "$SCRATCH/shot.0001.json" --render-args "--crop 0,0,1,1" -o "$SCRATCH/x" --local
expect_error "missing tools" "/nonexistent/deeprender: not found" \
  "$tool" submit "$SCRATCH/shot.0001.json" --bin-dir /nonexistent -o "$SCRATCH/x" --local
printf '{"camera": ' > "$SCRATCH/trunc.json"
expect_error "scene that is not JSON" "trunc.json: not valid JSON" "$tool" submit "$SCRATCH/trunc.json" -o "$SCRATCH/x" --local
expect_error "no Slurm on PATH" "sbatch: cannot run it" env PATH=/nonexistent "$tool" submit "$SCRATCH/shot.0001.json" -o "$SCRATCH/x"
expect_error "status of a folder without a job" "no deepfarm job here" "$tool" status "$SCRATCH/taken"
check "refusals left no job folder" [ ! -e "$SCRATCH/x" ]
rc=0; "$tool" submit "$SCRATCH/shot.0001.json" -o "$SCRATCH/x" --cpus-per-task 0 2> /dev/null || rc=$?
check "bad --cpus-per-task is a usage error (2)" [ "$rc" = 2 ]
rc=0; "$tool" 2> /dev/null || rc=$?
check "no subcommand is a usage error (2)" [ "$rc" = 2 ]
finish
