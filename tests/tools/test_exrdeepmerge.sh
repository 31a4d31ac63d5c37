#!/usr/bin/env bash
# exrdeepmerge as a process: help, real output (checked with exrdeepinfo and oiiotool), --matte,
# input order, refusing to overwrite, output == input, damaged and missing inputs.
# Usage: test_exrdeepmerge.sh BIN_DIR SHARED_DATA SCRATCH_DIR
set -u
BIN=$1 DATA=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT" || exit 1
TOOL=$BIN/exrdeepmerge
W=$DATA/openexr-images/LowResLeftView_
fail() { echo "FAIL: $*" >&2; exit 1; }
# info FILE KEY: one field of exrdeepinfo's JSON for part 0.
info() { "$BIN/exrdeepinfo" --json "$1" | python3 -c "import json,sys; print(json.loads(sys.stdin.readline())['$2'])"; }
[ -x "$BIN/exrdeepinfo" ] || fail "exrdeepinfo is needed to check outputs"

# Help and version.
"$TOOL" --help > "$OUT/help.txt" || fail "--help exit status"
grep -q "Example:" "$OUT/help.txt" || fail "--help has no example"
grep -q -- "--matte" "$OUT/help.txt" || fail "--help does not list --matte"
"$TOOL" --version | grep -q libdeep || fail "--version"

# A real merge: every sample of the three passes, no matte, order-independent bits.
"$TOOL" "${W}Balls.exr" "${W}Leaves.exr" "${W}Trunks.exr" -o "$OUT/all.exr" --threads 2 || fail "merge"
[ "$(info "$OUT/all.exr" samples)" = 503890 ] || fail "sample count is not 162877 + 291861 + 49152"
[ "$(info "$OUT/all.exr" matte)" = 0 ] || fail "matte samples without --matte"
[ "$(info "$OUT/all.exr" sorted)" = True ] || fail "merged samples are not sorted"
# --tidy: coincident point samples combined (86 of them in these passes), the result tidy.
"$TOOL" "${W}Balls.exr" "${W}Leaves.exr" "${W}Trunks.exr" -o "$OUT/tidy.exr" --tidy || fail "--tidy"
[ "$(info "$OUT/tidy.exr" state_measured)" = tidy ] || fail "--tidy result is not tidy"
[ "$(info "$OUT/tidy.exr" samples)" = 503804 ] || fail "--tidy: expected 503804 samples"
# The per-pixel work limit of --tidy: one error naming the pixel, nothing written.
"$TOOL" "${W}Balls.exr" "${W}Leaves.exr" -o "$OUT/limit.exr" --tidy --max-pieces-per-pixel 1 2> "$OUT/limit.txt"
[ $? = 1 ] || fail "--max-pieces-per-pixel 1: exit status"
grep -qE "^exrdeepmerge: the merge of the inputs: tidy: pixel \([0-9]+, [0-9]+\): [0-9]+ samples overlap .*maxPiecesPerPixel" "$OUT/limit.txt" || fail "limit message: $(cat "$OUT/limit.txt")"
[ "$(wc -l < "$OUT/limit.txt")" = 1 ] || fail "the limit error is not one line"
[ -e "$OUT/limit.exr" ] && fail "output written past the limit"

# Input order does not change the samples, as oiiotool reads them (small masked OpenDCX files).
X=$DATA/opendcx/dcx_
"$TOOL" "${X}paper_caseA.exr" "${X}paper_caseB.exr" "${X}matte.exr" -o "$OUT/abc.exr" --threads 1 || fail "merge 2"
"$TOOL" "${X}matte.exr" "${X}paper_caseA.exr" "${X}paper_caseB.exr" -o "$OUT/cab.exr" || fail "merge 3"
oiiotool --dumpdata "$OUT/abc.exr" | tail -n +2 > "$OUT/abc.txt" || fail "oiiotool cannot read the output"
oiiotool --dumpdata "$OUT/cab.exr" | tail -n +2 > "$OUT/cab.txt"
cmp -s "$OUT/abc.txt" "$OUT/cab.txt" || fail "input order changed the samples"
grep -q "Pixel (1, 2): 6 samples" "$OUT/abc.txt" || fail "pixel (1,2) should hold 2 + 2 + 2 samples"

# --matte marks exactly that input's samples.
"$TOOL" "${W}Balls.exr" --matte "${W}Leaves.exr" "${W}Trunks.exr" -o "$OUT/matte.exr" || fail "--matte"
[ "$(info "$OUT/matte.exr" matte)" = 291861 ] || fail "--matte should mark the 291861 Leaves samples only"
[ "$(info "$OUT/matte.exr" has_masks)" = True ] || fail "matte flags not written"
"$TOOL" --matte "${W}Balls.exr" --matte "${W}Leaves.exr" "${W}Trunks.exr" -o "$OUT/matte2.exr" || fail "two --matte"
[ "$(info "$OUT/matte2.exr" matte)" = 454738 ] || fail "two --matte inputs: expected 162877 + 291861"
# Seen by a third-party reader: the matte input's sample has flags 2, the other keeps its own.
"$TOOL" "$DATA/opendcx/dcx_paper_caseA.exr" --matte "$DATA/oiio/testsuite_iinfo_src_tinydeep.exr" \
    -o "$OUT/tiny.exr" || fail "tiny merge"
oiiotool --dumpdata "$OUT/tiny.exr" > "$OUT/tiny.txt"
grep -q "Pixel (2, 2): 1 samples : .*Z=10 .*deepmeta.flags=2" "$OUT/tiny.txt" || fail "matte flag not in the file"
grep -q "Pixel (1, 2): 2 samples : .*deepmeta.flags=1 / .*deepmeta.flags=1" "$OUT/tiny.txt" ||
    fail "the other input's flags changed"

# Refuses to overwrite without --force, and to write over an input even with it.
"$TOOL" "${W}Trunks.exr" -o "$OUT/all.exr" 2> "$OUT/err.txt" && fail "overwrote without --force"
grep -q "already exists" "$OUT/err.txt" || fail "no clear message for an existing output"
[ "$(info "$OUT/all.exr" samples)" = 503890 ] || fail "the refused output was touched"
"$TOOL" "${W}Trunks.exr" -o "$OUT/all.exr" --force || fail "--force"
[ "$(info "$OUT/all.exr" samples)" = 49152 ] || fail "--force did not replace the output"
cp "${W}Trunks.exr" "$OUT/in.exr" && chmod u+w "$OUT/in.exr"
"$TOOL" "$OUT/in.exr" "${W}Balls.exr" -o "$OUT/./in.exr" --force 2> "$OUT/err.txt" && fail "output == input accepted"
grep -q "also an input" "$OUT/err.txt" || fail "no clear message for output == input"
cmp -s "$OUT/in.exr" "${W}Trunks.exr" || fail "the input was modified"

# Damaged and missing inputs: one line naming the file, exit 1, no output, no temporary left.
# Every damaged file is read in-process by damaged_test.cpp; here the tool's error path runs on
# every 8th of them (one process each is slow under sanitizers), plus the one whose OpenEXR
# message holds a newline.
n=0
for bad in "$DATA"/damaged/*; do
    [ -f "$bad" ] && [ "${bad%.rst}" = "$bad" ] || continue
    n=$((n + 1))
    [ $((n % 8)) = 1 ] || [ "${bad##*/}" = clusterfuzz-testcase-minimized-openexr_exrcheck_fuzzer-4675763792117760 ] ||
        continue
    err=$("$TOOL" "$bad" "${X}matte.exr" -o "$OUT/bad.exr" 2>&1 > /dev/null)
    rc=$?
    [ $rc = 1 ] || fail "$bad: exit status $rc, expected 1"
    [ "${err/$'\n'/}" = "$err" ] || fail "$bad: the error is not one line: $err"
    [ "${err/${bad##*/}/}" != "$err" ] || fail "$bad: the error does not name the file: $err"
    [ -e "$OUT/bad.exr" ] && fail "$bad: an output was written"
done
"$TOOL" "$OUT/missing.exr" -o "$OUT/bad.exr" 2> "$OUT/err.txt"
[ $? = 1 ] || fail "missing input: exit status"
grep -q "missing.exr" "$OUT/err.txt" || fail "missing input: message does not name the file"
ls -a "$OUT" | grep -q "\.tmp" && fail "a temporary file was left behind"
"$TOOL" -o "$OUT/none.exr" 2> /dev/null && fail "no inputs accepted"
"$TOOL" "${W}Trunks.exr" 2> /dev/null
[ $? = 2 ] || fail "a missing -o is not a usage error"
echo "test_exrdeepmerge: ok"
