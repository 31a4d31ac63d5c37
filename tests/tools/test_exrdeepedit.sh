#!/usr/bin/env bash
# exrdeepedit as a process: help, every edit on real files (checked with exrdeepinfo and
# oiiotool), selections, refusing to overwrite, output == input, damaged and missing inputs.
# Usage: test_exrdeepedit.sh BIN_DIR SHARED_DATA SCRATCH_DIR
set -u
BIN=$1 DATA=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT" || exit 1
TOOL=$BIN/exrdeepedit
DCX=$DATA/opendcx/dcx_random.exr
IDS=$DATA/openexr/objectid.deep.exr
TRUNKS=$DATA/openexr-images/LowResLeftView_Trunks.exr
fail() { echo "FAIL: $*" >&2; exit 1; }
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }
# The sample values oiiotool reads, without the mask and flag channels.
values() { oiiotool --dumpdata "$1" | tail -n +2 | sed -E 's/ deep(abuf|meta)\.[a-z0-9]+=[^ ]*//g'; }
[ -x "$BIN/exrdeepinfo" ] || fail "exrdeepinfo is needed to check outputs"

"$TOOL" --help > "$OUT/help.txt" || fail "--help exit status"
grep -q "Example:" "$OUT/help.txt" || fail "--help has no example"
for o in --set-matte --clear-matte --set-hard-surface --clear-hard-surface --premult-coverage \
    --unpremult-coverage --select-id --crop --zrange --outside --threads --force --part; do
    grep -q -- "$o" "$OUT/help.txt" || fail "--help does not list $o"
done

# Matte on a legacy file: every sample, flags written, colour untouched; clearing restores it.
"$TOOL" "$TRUNKS" -o "$OUT/m.exr" --set-matte || fail "--set-matte"
[ "$(info "$OUT/m.exr" matte)" = 49152 ] || fail "not every sample is matte"
[ "$(info "$OUT/m.exr" has_masks)" = True ] || fail "flags not written"
"$TOOL" "$OUT/m.exr" -o "$OUT/mc.exr" --clear-matte --threads 1 || fail "--clear-matte"
[ "$(info "$OUT/mc.exr" matte)" = 0 ] || fail "matte not cleared"
values "$TRUNKS" > "$OUT/a.txt"
values "$OUT/mc.exr" > "$OUT/b.txt"
cmp -s "$OUT/a.txt" "$OUT/b.txt" || fail "set + clear matte changed sample values"

# Selection by a UINT id: exactly the samples oiiotool sees with that id.
want=$(oiiotool --dumpdata "$IDS" | grep -oE "particleid=50( |$)" | wc -l)
[ "$want" -gt 0 ] || fail "no samples with particleid 50 in $IDS"
"$TOOL" "$IDS" -o "$OUT/id.exr" --set-matte --select-id particleid=50 || fail "--select-id"
[ "$(info "$OUT/id.exr" matte)" = "$want" ] || fail "--select-id marked $(info "$OUT/id.exr" matte), expected $want"
"$TOOL" "$IDS" -o "$OUT/idinv.exr" --set-hard-surface --select-id particleid=50 --invert || fail "--invert"
[ "$(info "$OUT/idinv.exr" hard_surface)" = $(($(info "$IDS" samples) - want)) ] || fail "--invert count"
"$TOOL" "$IDS" -o "$OUT/x.exr" --set-matte --select-id nosuch=1 2> "$OUT/err.txt" && fail "unknown id channel accepted"
grep -q "nosuch" "$OUT/err.txt" || fail "no clear message for an unknown id channel"

# Depth: --zrange with a flag option selects, without one crops (splitting volumes).
"$TOOL" "$DCX" -o "$OUT/zsel.exr" --clear-matte --zrange 2,5 --outside || fail "--zrange selection"
[ "$(info "$OUT/zsel.exr" samples)" = 3060 ] || fail "a selection dropped samples"
[ "$(info "$OUT/zsel.exr" matte)" -lt 1592 ] || fail "no matte cleared outside 2..5"
"$TOOL" "$DCX" -o "$OUT/zin.exr" --zrange 2,5 || fail "--zrange crop"
"$TOOL" "$DCX" -o "$OUT/zout.exr" --zrange 2,5 --outside || fail "--zrange --outside crop"
points=$(($(info "$OUT/zin.exr" point_samples) + $(info "$OUT/zout.exr" point_samples)))
[ "$points" = 1270 ] || fail "point samples inside + outside = $points, expected 1270"
[ $(($(info "$OUT/zin.exr" samples) + $(info "$OUT/zout.exr" samples))) -gt 3060 ] || fail "no volume was split"
oiiotool --dumpdata "$OUT/zin.exr" | grep -oE " Z=[0-9.e+-]+" | sed 's/ Z=//' |
    awk '$1 < 2 || $1 > 5 { bad = 1 } END { exit bad }' || fail "a kept sample starts outside 2..5"

# Box crop, and coverage premultiply / unpremultiply keep the masks.
"$TOOL" "$DCX" -o "$OUT/crop.exr" --crop 4,4,11,19 || fail "--crop"
"$BIN/exrdeepinfo" "$OUT/crop.exr" | grep -q "data window     (4 4) - (11 19)" || fail "crop data window"
"$BIN/exrdeepinfo" "$OUT/crop.exr" | grep -q "display window  (0 0) - (31 31)" || fail "crop display window"
"$TOOL" "$DCX" -o "$OUT/pc.exr" --premult-coverage || fail "--premult-coverage"
"$TOOL" "$OUT/pc.exr" -o "$OUT/upc.exr" --unpremult-coverage || fail "--unpremult-coverage"
for f in pc upc; do
    [ "$(info "$OUT/$f.exr" mask_coverage)" = "$(info "$DCX" mask_coverage)" ] || fail "$f changed masks"
done
values "$DCX" | head -40 > "$OUT/a.txt"
values "$OUT/pc.exr" | head -40 > "$OUT/b.txt"
cmp -s "$OUT/a.txt" "$OUT/b.txt" && fail "--premult-coverage changed nothing"

# Usage errors and refusals.
"$TOOL" "$DCX" -o "$OUT/x.exr" 2> /dev/null && fail "no edit accepted"
"$TOOL" "$DCX" -o "$OUT/x.exr" --select-id id=1 2> /dev/null && fail "--select-id without a flag option accepted"
"$TOOL" "$DCX" -o "$OUT/x.exr" --set-matte --clear-matte 2> /dev/null
[ $? = 2 ] || fail "--set-matte with --clear-matte is not a usage error"
"$TOOL" "$DCX" -o "$OUT/x.exr" --crop 1,2,3 2> /dev/null && fail "bad --crop accepted"
"$TOOL" "$DCX" -o "$OUT/x.exr" --zrange 5,2 2> /dev/null && fail "near > far accepted"
"$TOOL" "$DCX" -o "$OUT/crop.exr" --crop 0,0,3,3 2> "$OUT/err.txt" && fail "overwrote without --force"
grep -q "already exists" "$OUT/err.txt" || fail "no clear message for an existing output"
"$TOOL" "$DCX" -o "$OUT/crop.exr" --crop 0,0,3,3 --force || fail "--force"
"$BIN/exrdeepinfo" "$OUT/crop.exr" | grep -q "data window     (0 0) - (3 3)" || fail "--force did not replace"
cp "$DCX" "$OUT/in.exr" && chmod u+w "$OUT/in.exr"
"$TOOL" "$OUT/in.exr" -o "$OUT/in.exr" --set-matte --force 2> "$OUT/err.txt" && fail "output == input accepted"
grep -q "also an input" "$OUT/err.txt" || fail "no clear message for output == input"
cmp -s "$OUT/in.exr" "$DCX" || fail "the input was modified"

# Every damaged file is read in-process by damaged_test.cpp; here the tool's error path runs on
# every 8th of them (one process each is slow under sanitizers), plus the one whose OpenEXR
# message holds a newline.
n=0
for bad in "$DATA"/damaged/*; do
    [ -f "$bad" ] && [ "${bad%.rst}" = "$bad" ] || continue
    n=$((n + 1))
    [ $((n % 8)) = 1 ] || [ "${bad##*/}" = clusterfuzz-testcase-minimized-openexr_exrcheck_fuzzer-4675763792117760 ] ||
        continue
    err=$("$TOOL" "$bad" -o "$OUT/bad.exr" --set-matte 2>&1 > /dev/null)
    rc=$?
    [ $rc = 1 ] || fail "$bad: exit status $rc, expected 1"
    [ "${err/$'\n'/}" = "$err" ] || fail "$bad: the error is not one line: $err"
    [ "${err/${bad##*/}/}" != "$err" ] || fail "$bad: the error does not name the file: $err"
    [ -e "$OUT/bad.exr" ] && fail "$bad: an output was written"
done
"$TOOL" "$OUT/missing.exr" -o "$OUT/bad.exr" --set-matte 2> "$OUT/err.txt"
[ $? = 1 ] || fail "missing input: exit status"
grep -q "missing.exr" "$OUT/err.txt" || fail "missing input: message does not name the file"
"$TOOL" "$DATA/openexr-images/Stereo_Trunks.exr" --part 7 -o "$OUT/bad.exr" --set-matte 2> /dev/null
[ $? = 1 ] || fail "a part that does not exist: exit status"
"$TOOL" "$DATA/openexr-images/Stereo_Trunks.exr" --part 1 -o "$OUT/part1.exr" --set-matte || fail "--part 1"
ls -a "$OUT" | grep -q "\.tmp" && fail "a temporary file was left behind"
echo "test_exrdeepedit: ok"
