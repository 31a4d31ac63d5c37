#!/usr/bin/env bash
# exrdeepinfo as a process: help, version, real figures on shared files (checked independently
# with oiiotool --stats and with a Python reading of OpenDCX's sample list), JSON, and errors.
source "$(dirname "$0")/lib.sh"
tool="$BIN/exrdeepinfo"
random="$DATA/opendcx/dcx_random.exr"
stereo="$DATA/openexr-images/Stereo_Trunks.exr"

out=$("$tool" --help); check "--help exits 0" true
check "--help shows an example" grep -q "Example:" <<< "$out"
check "--help example runs exrdeepinfo on a file" grep -q "exrdeepinfo .*\.exr" <<< "$out"
check "--version names libdeep" grep -Eq "libdeep [0-9]+\.[0-9]+\.[0-9]+" <<< "$("$tool" --version)"

# Text output. Figures from `oiiotool --stats`: dcx_random 3060 samples, 882 pixels with
# samples, max 6; Stereo_Trunks 172743 / 155575 and 193453 / 176381.
out=$("$tool" "$random")
check "text: total samples" grep -q "samples         3060 in 882 of 1024 pixels" <<< "$out"
check "text: max samples" grep -q "samples/pixel   max 6," <<< "$out"
check "text: masks present" grep -q "masks           yes" <<< "$out"
check "text: mask channel roles" grep -q "deepabuf.sp1 float mask-low, deepabuf.sp2 float mask-high" <<< "$out"
check "text: flags (NOTES.md census)" grep -q "hard surface 1516, volumetric 1544, matte 1592" <<< "$out"
check "text: state line" grep -q "tidy/sorted/non-overlapping: measured messy, deepImageState says messy (attribute absent)" <<< "$out"
out=$("$tool" "$stereo")
check "two parts listed" grep -q '1 "rgba.right" deepscanline (deep)' <<< "$out"
check "every deep part described" test "$(grep -c '^part ' <<< "$out")" -eq 2
check "left part samples" grep -q "172743 in 155575 of 1562880 pixels" <<< "$out"
check "right part samples" grep -q "193453 in 176381 of 1532762 pixels" <<< "$out"
out=$("$tool" --part rgba.right "$stereo")
check "--part NAME picks one part" test "$(grep -c '^part ' <<< "$out")" -eq 1
check "--part NAME picks the right one" grep -q "193453 in 176381" <<< "$out"
out=$("$tool" --part 0 "$stereo" --threads 1)
check "--part N with --threads 1" grep -q "172743 in 155575" <<< "$out"

# JSON: one object, the required keys, values recomputed from OpenDCX's own sample list.
"$tool" --json "$random" > "$SCRATCH/random.json"
check "--json matches dcx_random.samples.json" python3 - "$SCRATCH/random.json" "$DATA/opendcx/dcx_random.samples.json" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
assert len(lines) == 1, lines
d = json.loads(lines[0])
for k in ["parts", "channels", "samples", "pixels_with_samples", "max_samples_per_pixel", "has_masks",
          "hard_surface", "matte", "volumetric", "tidy"]:
    assert k in d, k
ref = json.load(open(sys.argv[2]))
samples = [s for p in ref["pixels"] for s in p["samples"]]
cov = [0] * 65
for s in samples: cov[bin(int(s["mask"], 16)).count("1")] += 1
expect = {
    "samples": len(samples),
    "pixels_with_samples": len(ref["pixels"]),
    "max_samples_per_pixel": max(len(p["samples"]) for p in ref["pixels"]),
    "has_masks": True,
    "hard_surface": sum(1 for s in samples if s["flags"] & 1),
    "volumetric": sum(1 for s in samples if not s["flags"] & 1),
    "matte": sum(1 for s in samples if s["flags"] & 2),
    "point_samples": sum(1 for s in samples if s["Zb"] == s["Zf"]),
    "volume_samples": sum(1 for s in samples if s["Zb"] > s["Zf"]),
    "mask_coverage": cov,
    "pixels": ref["width"] * ref["height"],
    "tidy": False,
}
for k, v in expect.items():
    assert d[k] == v, (k, d[k], v)
assert (d["samples"], d["hard_surface"], d["matte"]) == (3060, 1516, 1592)
assert d["parts"] == [{"index": 0, "name": "", "type": "deepscanline", "deep": True}], d["parts"]
names = [c["name"] for c in d["channels"]]
assert names == ["A", "B", "G", "R", "Z", "ZBack", "deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags"], names
PY
"$tool" --json "$DATA/oiio/testsuite_oiiotool-deep_src_deepalpha.exr" "$DATA/openexr/11.deep.exr" > "$SCRATCH/two.json"
check "--json, two files: one object a line, oiiotool --stats figures" python3 - "$SCRATCH/two.json" <<'PY'
import json, sys
a, b = [json.loads(l) for l in open(sys.argv[1]).read().splitlines()]
assert a["type"] == "deeptile" and a["samples"] == 28846 and a["pixels_with_samples"] == 4544
assert a["max_samples_per_pixel"] == 22 and a["has_masks"] is False and a["hard_surface"] == 0
assert a["volumetric"] == 28846 and a["matte"] == 0 and a["mask_coverage"][0] == 28846
assert b["samples"] == 6056 and b["pixels_with_samples"] == 5956 and b["max_samples_per_pixel"] == 2
assert b["tidy"] is True and b["state_claimed"] == "tidy" and b["state_attribute"] is True
assert any(c["type"] == "uint" and c["role"] == "id" for c in b["channels"])
PY

# Errors: exit 1, one stderr line naming the file; the other files are still described.
damaged="$DATA/damaged/clusterfuzz-testcase-minimized-openexr_deepscanlines_fuzzer-5642309123964928"
expect_error "damaged file" "^exrdeepinfo: $damaged: " "$tool" "$damaged"
expect_error "missing file" "^exrdeepinfo: $SCRATCH/none.exr: .*No such file" "$tool" "$SCRATCH/none.exr"
expect_error "flat file" "not a deep image" "$tool" "$DATA/openexr-images/LowResLeftView_composited.exr"
expect_error "missing part" "no part 7" "$tool" --part 7 "$random"
rc=0; "$tool" --json "$SCRATCH/none.exr" "$random" > "$SCRATCH/out.json" 2> /dev/null || rc=$?
check "a bad file among good ones: exit 1" test "$rc" -eq 1
check "a bad file among good ones: the good one is described" grep -q '"samples":3060' "$SCRATCH/out.json"
rc=0; "$tool" > /dev/null 2>&1 || rc=$?
check "no file is a usage error (2)" test "$rc" -eq 2
finish
