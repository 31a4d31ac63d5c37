#!/usr/bin/env bash
# HBAO against ray-traced AO on samples/scenes/pbr_sweep.json: error (mean, 95th percentile) and
# time per setting, a table in docs/results/ao.md and an image grid docs/results/ao-grid.png
# (DOCS_DIR: both there instead).
# Usage: bench/run_ao.sh [BUILD_DIR] [WIDTH] [REFERENCE_RAYS]   (defaults: build 160 256)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
width=${2:-160}
rays=${3:-256}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/bin/bench_ao_compare" "$here/../samples/scenes/pbr_sweep.json" "$work" --width "$width" --reference-rays "$rays" | tee "$work/log.txt"
# Grid: reference, 1 ray a subpixel is not an image here; HBAO settings in rows.
row() { oiiotool "$@" --mosaic:pad=4 "$#"x1 -o "$work/row_$(basename "$1" .png).png"; echo "$work/row_$(basename "$1" .png).png"; }
r0=$(row "$work/reference.png" "$work/hbao_4x4.png" "$work/hbao_8x8.png" "$work/hbao_16x16.png")
r1=$(row "$work/hbao_4x4_blur.png" "$work/hbao_6x6_blur.png" "$work/hbao_8x8_blur.png" "$work/hbao_16x16_blur.png")
r2=$(row "$work/hbao_4x4_blur_half.png" "$work/hbao_6x6_blur_half.png" "$work/hbao_8x8_blur_half.png" "$work/hbao_16x16_blur_half.png")
oiiotool "$r0" "$r1" "$r2" --mosaic:pad=4 1x3 -o "${DOCS_DIR:-$here/../docs/results}/ao-grid.png"
/usr/bin/python3 - "$work/ao.tsv" "$work/log.txt" "${DOCS_DIR:-$here/../docs/results}/ao.md" "$width" "$rays" <<'PY'
import csv, os, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
log = open(sys.argv[2]).read().splitlines()[0]
width, rays = sys.argv[4], sys.argv[5]
out = ["# Ambient occlusion: ray traced and HBAO", "",
       "The renderer's AO (`--ao ray|hbao|off`, on when the scene has `\"ambient_occlusion\": {\"radius\": R}`):",
       "", "- **ray** (the default): cosine-weighted Embree rays out to R from every shading point; by default 64",
       "  a pixel (one a camera sample in ray mode, 32 a vertex in reyes mode), `--ao-samples` to change.",
       "- **hbao**: horizon-based AO (Bavoil and Sainz) on the renderer's own subpixel buffers (the nearest",
       "  surface of each of the 64 subpixels of every pixel: depth, normal, position): `--hbao-directions`,",
       "  `--hbao-steps`, radius R (projected, capped at 48 pixels), `--hbao-bias` (degrees, default 10),",
       "  attenuation W(r) = 1 - r^2, per-pixel rotation and per-subpixel jitter, a cross-bilateral blur",
       "  (depth and normal aware, `--hbao-no-blur`), `--hbao-half` (4x4 texels a pixel). A deep sample's",
       "  HBAO is the mean over the subpixels its mask covers; hidden samples get the visible surface's value",
       "  (screen space knows nothing else). Crops pad the buffers by the 48-pixel cap, so a farm tile sees",
       "  the whole frame's neighbourhood.",
       "", "Both multiply the environment term of the beauty (and the 0.25 ambient of the headlight model) and",
       "are written as the `ao` AOV (`--aov ao`).", "",
       f"## Measured (bench/run_ao.sh {width} {rays}; samples/scenes/pbr_sweep.json at {width} pixels wide)", "",
       f"Reference: ray-traced AO with {rays} rays a subpixel texel. {log}.",
       "Errors are |AO - reference| over every texel that sees a surface (mean, 95th percentile), and over",
       "pixels (the mean of each pixel's 64 texels, what a full-mask deep sample carries). Time: one thread,",
       "the HBAO pass only (the subpixel buffer is shared with the render).", "",
       "| setting | time (s) | mean | p95 | pixel mean | pixel p95 |", "|---|---|---|---|---|---|"]
for r in rows:
    name = "ray-traced, 1 ray a subpixel (the default cost)" if r["setting"] == "ray1" else r["setting"]
    out.append(f"| {name} | {float(r['seconds']):.3f} | {float(r['mean_error']):.4f} | {float(r['p95_error']):.4f} | "
               f"{float(r['pixel_mean_error']):.4f} | {float(r['pixel_p95_error']):.4f} |")
out += ["", "![AO grid](ao-grid.png)", "",
        "Grid, top row: reference, HBAO 4x4, 8x8, 16x16 (no blur); middle: 4x4, 6x6, 8x8, 16x16 blurred;",
        "bottom: the same at half resolution.", ""]
open(sys.argv[3], "w").write("\n".join(out) + "\n")
PY
echo "wrote ${DOCS_DIR:-docs/results}/ao.md and ao-grid.png"
