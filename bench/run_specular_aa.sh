#!/usr/bin/env bash
# Micropolygon highlights against the ray render on samples/scenes/everything.json: for each
# shading rate and specular widening (--specular-aa, 0 = off), max and mean |reyes - ray| of the
# flattened beauty (R, G, B), the pixels off by more than 0.02, and each highlight's energy over
# the reference's (the specular AOV summed over the highlight's pixels grown by 3; a highlight: a
# connected set of ray-render pixels whose specular exceeds 0.5). The ray render at 64 samples a
# pixel is no reference for a highlight as sharp as the chrome ball's (its energy there ranges
# from 42 to 266 over seeds): the reference energy is a ray render of each highlight's pixels at
# 16 times the resolution (256 x 64 camera samples a pixel), its sum / 256.
# RATES, WIDENINGS and FILTERS (--specular-filter: sample, widen, footprint) list the runs; REFS (the
# reference energies, comma-separated, largest highlight first) skips the supersampled renders.
# Usage: bench/run_specular_aa.sh [BUILD_DIR] [RESOLUTION]   (defaults: build 160x90)
# Prints a tab-separated table.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
res=${2:-160x90}
scene=$here/../samples/scenes/everything.json
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flat() { "$build/bin/exrdeepflatten" "$1" -o "$2" > /dev/null; }
"$build/bin/deeprender" "$scene" -o "$work/ray.exr" --resolution "$res" --aov specular > /dev/null
flat "$work/ray.exr" "$work/ray_flat.exr"
runs=()
rates=${RATES:-1 0.5 0.25 0.1}
widenings=${WIDENINGS:-0 0.25 0.5 1}
filters=${FILTERS:-widen}
for rate in $rates; do
  for filter in $filters; do
    for aa in $widenings; do
      name="reyes_${rate}_${filter}_${aa}"
      "$build/bin/deeprender" "$scene" --mode reyes -o "$work/$name.exr" --resolution "$res" \
        --aov specular --shading-rate "$rate" --specular-aa "$aa" --specular-filter "$filter" \
        > /dev/null
      flat "$work/$name.exr" "$work/${name}_flat.exr"
      runs+=("$rate:$filter:$aa:$work/${name}_flat.exr")
    done
  done
done
/usr/bin/python3 - "$work/ray_flat.exr" "$build" "$scene" "$res" "$work" "${runs[@]}" <<'PY'
import os, subprocess, sys
import numpy as np
import OpenImageIO as oiio
build, scene, res, work = sys.argv[2:6]
W, H = (int(v) for v in res.split("x"))

def load(path):
    buf = oiio.ImageBuf(path)
    names = list(buf.spec().channelnames)
    px = buf.get_pixels(oiio.FLOAT)
    beauty = px[:, :, [names.index(c) for c in ("R", "G", "B")]]
    spec = px[:, :, [names.index(c) for c in ("specular.R", "specular.G", "specular.B")]].sum(axis=2)
    return beauty, spec

ray, rayspec = load(sys.argv[1])
# Highlights: 4-connected components of ray pixels with specular > 0.5, grown by 3 pixels.
mask = rayspec > 0.5
labels = np.zeros(mask.shape, int)
count = 0
for y, x in zip(*np.nonzero(mask)):
    if labels[y, x]:
        continue
    count += 1
    stack = [(y, x)]
    labels[y, x] = count
    while stack:
        cy, cx = stack.pop()
        for ny, nx in ((cy + 1, cx), (cy - 1, cx), (cy, cx + 1), (cy, cx - 1)):
            if 0 <= ny < mask.shape[0] and 0 <= nx < mask.shape[1] and mask[ny, nx] and not labels[ny, nx]:
                labels[ny, nx] = count
                stack.append((ny, nx))
regions = []
for k in range(1, count + 1):
    ys, xs = np.nonzero(labels == k)
    y0, y1 = max(0, ys.min() - 3), min(mask.shape[0], ys.max() + 4)
    x0, x1 = max(0, xs.min() - 3), min(mask.shape[1], xs.max() + 4)
    regions.append((y0, y1, x0, x1, float(rayspec[y0:y1, x0:x1].sum())))
regions.sort(key=lambda r: -r[4])
refs = [float(v) for v in os.environ["REFS"].split(",")] if os.environ.get("REFS") else []
for k, (y0, y1, x0, x1, e) in enumerate(regions if not refs else []):
    out = f"{work}/ss{k}.exr"
    subprocess.run([f"{build}/bin/deeprender", scene, "-o", out, "--resolution", f"{16 * W}x{16 * H}",
                    "--aov", "specular", "--crop", f"{16 * x0},{16 * y0},{16 * x1 - 1},{16 * y1 - 1}"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    subprocess.run([f"{build}/bin/exrdeepflatten", out, "-o", f"{work}/ss{k}_flat.exr"], check=True,
                   stdout=subprocess.DEVNULL)
    refs.append(float(load(f"{work}/ss{k}_flat.exr")[1].sum()) / 256)
print("highlights (reference energy; the 64-sample ray render's; region):",
      "; ".join(f"{ref:.2f}; {r[4]:.2f}; x {r[2]}-{r[3] - 1} y {r[0]}-{r[1] - 1}" for r, ref in zip(regions, refs)))
print("rate\tfilter\tspecular_aa\tmax\tmean\tpixels_over_0.02\tenergy_ratios\tworst_ratio")
ratios = [r[4] / ref for r, ref in zip(regions, refs)]
print("ray\t-\t-\t0\t0\t0\t" + ",".join(f"{r:.3f}" for r in ratios) +
      f"\t{max(ratios, key=lambda r: abs(r - 1)):.3f}")
for run in sys.argv[6:]:
    rate, filt, aa, path = run.split(":", 3)
    img, spec = load(path)
    d = np.abs(img - ray).max(axis=2)
    ratios = [float(spec[y0:y1, x0:x1].sum()) / ref for (y0, y1, x0, x1, e), ref in zip(regions, refs)]
    worst = max(ratios, key=lambda r: abs(r - 1)) if ratios else 1.0
    print(f"{rate}\t{filt}\t{aa}\t{d.max():.3f}\t{d.mean():.5f}\t{int((d > 0.02).sum())}\t"
          + ",".join(f"{r:.3f}" for r in ratios) + f"\t{worst:.3f}")
PY
