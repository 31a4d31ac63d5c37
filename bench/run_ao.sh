#!/usr/bin/env bash
# HBAO against ray-traced AO on samples/scenes/pbr_sweep.json (bench_ao_compare): per-pixel error
# (mean, 95th percentile) against the visibility and the obscurance references, time per setting,
# the contact means, a table in docs/results/ao.md and an image grid docs/results/ao-grid.png
# (DOCS_DIR: both there instead). The reading below the tables is written by hand.
# Usage: bench/run_ao.sh [BUILD_DIR] [WIDTH] [REFERENCE_RAYS]   (defaults: build 160 64)
# AO_RESULTS=DIR: tables and grid from a finished bench_ao_compare run's OUT_DIR (with log.txt).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
width=${2:-160}
rays=${3:-64}
docs=${DOCS_DIR:-$here/../docs/results}
if [ -n "${AO_RESULTS:-}" ]; then
  work=$AO_RESULTS
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  "$build/bin/bench_ao_compare" "$here/../samples/scenes/pbr_sweep.json" "$work" --width "$width" --reference-rays "$rays" | tee "$work/log.txt"
fi
row() { oiiotool "$@" --mosaic:pad=4 "$#"x1 -o "$work/row_$(basename "$1" .png).png"; echo "$work/row_$(basename "$1" .png).png"; }
r0=$(row "$work/reference_visibility.png" "$work/reference_obscurance.png" "$work/ray_vis_64_a_pixel_8x8.png" "$work/ray_obs_64_a_pixel_8x8.png")
r1=$(row "$work/hbao_1t_4x4.png" "$work/hbao_1t_8x8.png" "$work/hbao_1t_8x8_blur.png" "$work/hbao_1t_16x16_blur.png")
r2=$(row "$work/hbao_2t_8x8_blur.png" "$work/hbao_4t_8x8_blur.png" "$work/hbao_8t_8x8_blur.png" "$work/hbao_1t_8x8_blur_bias0.png")
oiiotool "$r0" "$r1" "$r2" --mosaic:pad=4 1x3 -o "$docs/ao-grid.png"
/usr/bin/python3 - "$work/ao.tsv" "$work/contact.tsv" "$work/log.txt" "$docs/ao.md" "$width" "$rays" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
contact = list(csv.DictReader(open(sys.argv[2]), delimiter="\t"))
log = open(sys.argv[3]).read().splitlines()[0]
width, rays = sys.argv[5], sys.argv[6]
out = ["# Ambient occlusion: ray traced and HBAO", "",
       "The renderer's AO (`--ao ray|hbao|off`, on when the scene has `\"ambient_occlusion\": {\"radius\": R}`):",
       "", "- **ray** (the default): cosine-weighted Embree rays out to R from every shading point; by default 64",
       "  a pixel (one a camera sample in ray mode, 32 a vertex in reyes mode), `--ao-samples` to change. It",
       "  estimates the unattenuated visibility: the cosine-weighted fraction of the hemisphere open out to R.",
       "- **hbao**: horizon-based AO (Bavoil and Sainz) on a buffer of the nearest surface (depth, normal,",
       "  position) at `--hbao-texels` 1 (pixel resolution, the default), 2 or 4 (`--hbao-half`) texels a",
       "  pixel side: `--hbao-directions`, `--hbao-steps`, radius R (projected, capped at 48 pixels),",
       "  `--hbao-bias` (degrees, default 10), per-pixel rotation and jitter, a cross-bilateral blur (depth and",
       "  normal aware, `--hbao-no-blur`). Horizons are measured in each direction's slice (the plane through",
       "  the eye holding the screen line) from the image plane, from the tangent's elevation up, so the",
       "  slices cover the sphere about the view direction. It estimates the attenuated obscurance",
       "  1 - (1/2pi) * integral of W(r) over the occluded solid angle (uniform, not cosine-weighted),",
       "  W(r) = 1 - (r/R)^2 at the distance r of the occluder. A deep sample's HBAO is the mean over the",
       "  texels its mask covers (at 1 texel a pixel: the pixel's value); hidden samples get the visible",
       "  surface's value (screen space knows nothing else). Crops pad the buffer by the 48-pixel cap, so",
       "  a farm tile sees the whole frame's neighbourhood.",
       "", "Both multiply the environment term of the beauty (and the 0.25 ambient of the headlight model) and",
       "are written as the `ao` AOV (`--aov ao`).", "",
       f"## Measured (bench/run_ao.sh build {width} {rays}; samples/scenes/pbr_sweep.json at {width} pixels wide)", "",
       f"{log}.", "",
       "Errors are per pixel (what a full-mask deep sample carries: the mean of the pixel's texels that see",
       "a surface) against two references, each the mean of two ray-traced runs at 8x8 texels a pixel",
       "(their noise: half the two runs' difference, above): **vis**, the unattenuated cosine-weighted",
       "visibility the renderer shows, and **obs**, the attenuated obscurance HBAO estimates (same W(r)",
       "and R). `ray_vis_N` / `ray_obs_N`: ray-traced AO of that quantity with N rays a pixel (`_KxK`: one",
       "ray at each of KxK points a pixel; without: all N at the pixel's one point). `hbao_Tt_DxS`: T",
       "texels a pixel side, D directions, S steps. cpu: one thread, the AO pass alone; buf: the buffer",
       "HBAO traces for itself (one thread; the ray AO uses the render's own shading points); wall: all",
       "threads of a 2-core machine shared with other jobs.", "",
       "| setting | buf s | cpu s | wall s | vis mean | vis p95 | obs mean | obs p95 |", "|---|---|---|---|---|---|---|---|"]
for r in rows:
    out.append(f"| {r['setting']} | {float(r['buffer_seconds']):.3f} | {float(r['cpu_seconds']):.3f} | {float(r['wall_seconds']):.3f} | "
               f"{float(r['vis_mean']):.4f} | {float(r['vis_p95']):.4f} | {float(r['obs_mean']):.4f} | {float(r['obs_p95']):.4f} |")
out += ["", "Contact (texels within 0.3 of a sphere's lowest point, 8x8 a pixel, 16 rays a texel): mean AO",
        "", "| region | texels | visibility | obscurance | obscurance, depth buffer only | hbao_1t_8x8_blur | same, bias 0 | hbao_8t_8x8_blur |",
        "|---|---|---|---|---|---|---|---|"]
for c in contact:
    vals = [c[k] for k in list(c.keys())[2:]]
    out.append(f"| {c['region']} | {c['texels']} | " + " | ".join(f"{float(v):.3f}" for v in vals) + " |")
out += ["", "![AO grid](ao-grid.png)", "",
        "Grid (per pixel), top row: visibility reference, obscurance reference, ray_vis_64_a_pixel_8x8,",
        "ray_obs_64_a_pixel_8x8; middle: hbao_1t_4x4, 1t_8x8, 1t_8x8_blur, 1t_16x16_blur; bottom: 2t, 4t, 8t",
        "8x8_blur and 1t_8x8_blur with bias 0.", ""]
open(sys.argv[4], "w").write("\n".join(out) + "\n")
PY
echo "wrote $docs/ao.md and ao-grid.png"
