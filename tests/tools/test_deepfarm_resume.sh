#!/usr/bin/env bash
# deepfarm resume --local: a job with a frame whose scene names a missing mesh and a frame with a
# tile that ended without a status; status says what resume would do; the mesh is put back and
# resume renders exactly those tiles again (the others keep inode and time), merges only their
# frames, and every frame is byte for byte the whole-frame render of the scene as it is now.
# The same through Slurm is in tests/farm/test-slurm-farm.sh.
source "$(dirname "$0")/lib.sh"
tool="$BIN/deepfarm"
res=96x54

python3 - "$SOURCE/samples/scenes/intersection.json" "$SCRATCH" << 'EOF'
import json, sys
scene = json.load(open(sys.argv[1]))
for frame in (1, 3, 2):
    scene["objects"][2]["transform"]["translate"][0] = 0.5 + 0.3 * (frame - 1)
    json.dump(scene, open(f"{sys.argv[2]}/shot.{frame:04d}.json", "w"))
json.dump(scene, open(f"{sys.argv[2]}/nomesh.json", "w"))  # frame 2 without the mesh
scene["objects"].append({"type": "mesh", "file": "wedge.obj", "material": "red"})
json.dump(scene, open(f"{sys.argv[2]}/shot.0002.json", "w"))
EOF
# The mesh frame 2 names, put back after the failure: one triangle in front of the box.
wedge() { printf 'v -1.5 0.2 1\nv 0.5 0.2 1.5\nv -0.5 1.6 1.2\nf 1 2 3\n' > "$SCRATCH/wedge.obj"; }

rc=0
"$tool" submit "$SCRATCH/shot.%04d.json" --frames 1-3 --tiles 2x2 --resolution $res -o "$SCRATCH/job" \
  --local --quiet > "$SCRATCH/first.report" 2> "$SCRATCH/first.err" || rc=$?
check "first run: frame 2 fails (exit 1)" [ "$rc" = 1 ]
check "first run: frames 1 and 3 done" [ "$(grep -c '^frame 000[13]: done' "$SCRATCH/first.report")" = 2 ]
check "first run: the missing mesh named" grep -q "frame 0002: tile r0c0 .*wedge.obj" "$SCRATCH/first.err"

# Frame 3's tile r0c1 as if its task had died: no status, its merge failed.
rm "$SCRATCH/job/status/frame.0003.r0c1.rc"
echo "1 100 101 node" > "$SCRATCH/job/status/frame.0003.merge.rc"

rc=0
"$tool" status "$SCRATCH/job" > "$SCRATCH/status.out" 2> "$SCRATCH/status.err" || rc=$?
cat "$SCRATCH/status.out"
check "status: exit 1" [ "$rc" = 1 ]
check "status: frame 3's tile without a status" \
  grep -q "^  tile r0c1 (crop 48,0,95,26): ended without a status" "$SCRATCH/status.out"
check "status: says what resume would do" grep -qx \
  "resume would render 5 tiles again (frame 0002: r0c0 r0c1 r1c0 r1c1; frame 0003: r0c1) and merge 2 frames (0002, 0003)" \
  "$SCRATCH/status.out"

# What resume must not touch: frame 1 and its tiles, frame 3's other tiles.
keep=("$SCRATCH/job/frame.0001.exr" "$SCRATCH/job/tiles/frame.0001."r{0,1}c{0,1}.exr
      "$SCRATCH/job/tiles/frame.0003."{r0c0,r1c0,r1c1}.exr "$SCRATCH/job/status/frame.0001.merge.rc")
stat -c '%n %i %.9Y' "${keep[@]}" > "$SCRATCH/kept.before"
redo_inode=$(stat -c %i "$SCRATCH/job/tiles/frame.0003.r0c1.exr")
sleep 1.1 # a rewritten file would get a later time

wedge
for f in 0001 0002 0003; do
  "$BIN/deeprender" "$SCRATCH/shot.$f.json" --resolution $res -o "$SCRATCH/whole.$f.exr" --quiet
done
t0=$(date +%s.%N)
rc=0
"$tool" resume "$SCRATCH/job" --quiet > "$SCRATCH/resume.report" 2> "$SCRATCH/resume.err" || rc=$?
cat "$SCRATCH/resume.report" "$SCRATCH/resume.err"
check "resume: exit 0" [ "$rc" = 0 ]
check "resume: every frame done" grep -q "^3 of 3 frames done, 0 failed" "$SCRATCH/resume.report"
for f in 0001 0002 0003; do
  check "resume: frame $f == the whole-frame render (cmp)" cmp "$SCRATCH/whole.$f.exr" "$SCRATCH/job/frame.$f.exr"
done
"$BIN/deeprender" "$SCRATCH/nomesh.json" --resolution $res -o "$SCRATCH/nomesh.exr" --quiet
check "resume: the fixed scene's frame has the mesh in it" bash -c "! cmp -s '$SCRATCH/whole.0002.exr' '$SCRATCH/nomesh.exr'"
stat -c '%n %i %.9Y' "${keep[@]}" > "$SCRATCH/kept.after"
check "resume: succeeded tiles and frame 1 untouched (inode, mtime)" cmp "$SCRATCH/kept.before" "$SCRATCH/kept.after"
check "resume: frame 3's tile r0c1 rendered again (new file)" \
  [ "$(stat -c %i "$SCRATCH/job/tiles/frame.0003.r0c1.exr")" != "$redo_inode" ]
# The tasks that ran, from their status files' start times.
ran=$(python3 -c "import glob, os, sys; print(' '.join(sorted(os.path.basename(f)[6:-3] for f in glob.glob(sys.argv[1] + '/status/*.rc') if float(open(f).read().split()[1]) > float(sys.argv[2]))))" "$SCRATCH/job" "$t0")
check "resume: ran exactly the 5 tiles and the 2 merges" \
  [ "$ran" = "0002.merge 0002.r0c0 0002.r0c1 0002.r1c0 0002.r1c1 0003.merge 0003.r0c1" ]
check "resume: no temporary files left in tiles/" no_temp_files "$SCRATCH/job/tiles"

# Nothing left to do: resume says so and changes nothing.
stat -c '%n %i %.9Y' "$SCRATCH/job/tiles/"* "$SCRATCH/job/"frame.*.exr > "$SCRATCH/all.before"
rc=0
"$tool" resume "$SCRATCH/job" > "$SCRATCH/again.report" 2> "$SCRATCH/again.err" || rc=$?
check "resume of a done job: exit 0" [ "$rc" = 0 ]
check "resume of a done job: nothing to do" grep -q "resume: nothing to do, every frame is done" "$SCRATCH/again.err"
stat -c '%n %i %.9Y' "$SCRATCH/job/tiles/"* "$SCRATCH/job/"frame.*.exr > "$SCRATCH/all.after"
check "resume of a done job: no file touched" cmp "$SCRATCH/all.before" "$SCRATCH/all.after"

expect_error "resume of a folder without a job" "no deepfarm job here" "$tool" resume "$SCRATCH"
finish
