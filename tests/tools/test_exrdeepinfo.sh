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

# --pixel: samples in depth order, masks top row first, flattened with and without masks.
caseB="$DATA/opendcx/dcx_paper_caseB.exr"
out=$("$tool" "$caseB" --pixel 1,2)
check "--pixel text: two samples" grep -q "pixel (1, 2): 2 samples in depth order; masks top row first" <<< "$out"
check "--pixel text: red card in front, left half" grep -q "sample 0 (file order 0): Z 1  ZBack 1  A 1  B 0  G 0  R 1" <<< "$out"
check "--pixel text: flags spelled out" grep -q "flags 0x0001 hard-surface  mask 0x0f0f0f0f0f0f0f0f  coverage 0.5" <<< "$out"
check "--pixel text: left-half mask drawn" test "$(grep -c '^      ####\.\.\.\.$' <<< "$out")" -eq 8
check "--pixel text: right-half mask drawn" test "$(grep -c '^      \.\.\.\.####$' <<< "$out")" -eq 8
# The paper's case B: 0.5 red + 0.5 blue, alpha 1 with masks; legacy sees red over all of it.
check "--pixel text: flattened with masks" grep -q "flattened:          A 1  B 0.5  G 0  R 0.5  Z 1$" <<< "$out"
check "--pixel text: flattened legacy" grep -q "flattened, legacy:  A 1  B 0  G 0  R 1  Z 1$" <<< "$out"
"$tool" "$random" --pixel 9,0 --json > "$SCRATCH/pixel_random.json"
check "--pixel --json on dcx_random (9, 0) matches dcx_random.samples.json" python3 - "$SCRATCH/pixel_random.json" "$DATA/opendcx/dcx_random.samples.json" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
assert len(lines) == 1, lines
d = json.loads(lines[0])
ref = json.load(open(sys.argv[2]))
px = [p for p in ref["pixels"] if (p["x"], p["y"]) == (9, 0)][0]["samples"]
order = sorted(range(len(px)), key=lambda i: (px[i]["Zf"], px[i]["Zb"]))  # stable: file order on ties
assert d["sample_count"] == 6 and len(d["samples"]) == 6, d["sample_count"]
assert (d["x"], d["y"], d["part"], d["file"].endswith("dcx_random.exr")) == (9, 0, 0, True)
for s, i in zip(d["samples"], order):
    r = px[i]
    assert s["file_index"] == i, (s["file_index"], i)
    assert (s["Z"], s["ZBack"], s["alpha"]) == (r["Zf"], r["Zb"], r["A"]), (s, r)
    assert all(s["channels"][c] == r[c] for c in "RGBA"), (s, r)
    assert int(s["mask"], 16) == int(r["mask"], 16) and s["flags"] == r["flags"], (s, r)
    assert s["hard_surface"] == bool(r["flags"] & 1) and s["matte"] == bool(r["flags"] & 2)
    m = int(r["mask"], 16) or (1 << 64) - 1
    assert s["coverage"] == (1.0 if int(r["mask"], 16) == 0 else bin(m).count("1") / 64)
    # Row 0 is the top of the pixel (sy = 7), column 0 its left (sx = 0).
    rows = ["".join("#" if m >> ((7 - row) * 8 + col) & 1 else "." for col in range(8)) for row in range(8)]
    assert s["mask_rows"] == rows, (s["mask_rows"], rows)
assert set(d["flattened"]) == {"A", "B", "G", "R", "Z"}, d["flattened"]
# Z: the front of the nearest sample adding alpha (2.63 is a matte, 4.65 has alpha 0).
assert 0 < d["flattened"]["A"] <= 1, d["flattened"]
assert d["flattened"]["Z"] == min(r["Zf"] for r in px if not r["flags"] & 2 and r["A"] > 0) == 6.067225456237793
PY
"$tool" "$SOURCE/samples/intersection.exr" --pixel 22,80 --json > "$SCRATCH/pixel_edge.json"
"$tool" "$SOURCE/samples/intersection.exr" --pixel 96,34 --json > "$SCRATCH/pixel_cross.json"
check "--pixel --json on intersection.exr: an edge and an intersection pixel" python3 - "$SCRATCH/pixel_edge.json" "$SCRATCH/pixel_cross.json" <<'PY'
import json, sys
edge, cross = (json.loads(open(f).read()) for f in sys.argv[1:])
# (22, 80): the box's corner covers the top two subpixels of the right column, over the floor.
s0, s1 = edge["samples"]
assert (s0["Z"], s0["ZBack"], s0["mask"], s0["coverage"]) == (8.859999656677246, 8.867500305175781, "0x8080000000000000", 0.03125)
assert s0["mask_rows"] == [".......#", ".......#"] + ["........"] * 6, s0["mask_rows"]
assert (s1["Z"], s1["mask"], s1["channels"]["R"]) == (20.0, "0xffffffffffffffff", 0.1800537109375)
# 2/64 of the box's red over 62/64 of the floor's grey.
assert abs(edge["flattened"]["R"] - (2 * 0.89990234375 + 62 * 0.1800537109375) / 64) < 1e-6, edge["flattened"]
assert edge["flattened"]["A"] == 1.0 and edge["flattened_legacy"]["R"] == 0.89990234375
# (96, 34): the box and the sphere interpenetrate. Hard-surface interpolation lets the rear one
# show through the overlap; legacy (volumes of alpha 1) keeps only the front one.
a, b, floor = cross["samples"]
assert (a["Z"], b["Z"], floor["Z"]) == (10.487500190734863, 10.5649995803833, 20.0)
assert b["Z"] < a["ZBack"]  # overlapping depth ranges
assert cross["flattened_legacy"]["R"] == a["channels"]["R"] == 0.89990234375
assert abs(cross["flattened"]["R"] - 0.85874939) < 1e-6 and cross["flattened"]["A"] == 1.0, cross["flattened"]
PY
expect_error "--pixel outside the data window names the window" \
  "^exrdeepinfo: $caseB: pixel (4, 0) is outside the data window (0 0) - (3 3)$" "$tool" "$caseB" --pixel 4,0
expect_error "--pixel negative" "outside the data window (0 0) - (3 3)" "$tool" "$caseB" --pixel 0,-1
rc=0; "$tool" "$caseB" --pixel 1x2 > /dev/null 2> "$SCRATCH/err.txt" || rc=$?
check "--pixel 1x2 is a usage error (2)" test "$rc" -eq 2
check "--pixel 1x2 says what is expected" grep -q "expected X,Y" "$SCRATCH/err.txt"
finish
