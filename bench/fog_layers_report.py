#!/usr/bin/env python3
"""Per-depth-layer errors of the deep defocus on the fog validation scene.
   fog_layers_report.py DIR    (DIR holds <part>_flat.exr (the pinhole deep render flattened), <part>_def.exr (defocused), <part>_t0.exr, <part>_t1.exr
                                for the parts of bench/defocus_fog_layers.py; see
                                bench/run_defocus_fog_layers.sh)
For each part: over the fog band (the frame less a 10 px border where the three fog slabs give at
least half of the pinhole image's luminance, the bench's rule) the mean |deep - truth| of R, G, B,
the truth's own noise (|seed 0 - seed 1|) and the ratio, the signed mean, and the columns where the
error is largest. The truths are 2x renders box-averaged."""
import sys

import numpy as np
import OpenImageIO as oiio

d = sys.argv[1]
parts = ["near", "mid", "far", "surfaces", "all"]


def read(path, scale=1):
    buf = oiio.ImageBuf(path)
    spec = buf.spec()
    px = buf.get_pixels(oiio.FLOAT).reshape(spec.height, spec.width, spec.nchannels)
    names = list(spec.channelnames)
    img = np.stack([px[:, :, names.index(c)] for c in "RGBA"], axis=-1).astype(np.float64)
    if scale > 1:
        h, w = img.shape[0] // scale, img.shape[1] // scale
        img = img.reshape(h, scale, w, scale, 4).mean(axis=(1, 3))
    return img


img = {p: {k: read(f"{d}/{p}_{k}.exr", 2 if k.startswith("t") else 1)
           for k in ("flat", "def", "t0", "t1")} for p in parts}
lum = lambda a: 0.2126 * a[..., 0] + 0.7152 * a[..., 1] + 0.0722 * a[..., 2]
h, w = img["all"]["flat"].shape[:2]
border = 10
frame = np.zeros((h, w), bool)
frame[border:h - border, border:w - border] = True
fog = sum(img[p]["flat"] for p in ("near", "mid", "far"))
band = frame & (lum(fog) >= 0.5 * lum(img["all"]["flat"])) & (lum(img["all"]["flat"]) > 0)
print(f"fog band: {band.sum()} of {frame.sum()} frame pixels")


def stats(p):
    e = img[p]["def"][..., :3] - img[p]["t0"][..., :3]
    n = img[p]["t1"][..., :3] - img[p]["t0"][..., :3]
    ae, an = np.abs(e).mean(-1), np.abs(n).mean(-1)
    return e, ae, an


print("| part | band mean \\|err\\| RGB | truth noise | x noise | signed mean (deep - truth) "
      "| signed, relative to the truth | frame max |")
print("|---|---:|---:|---:|---:|---:|---:|")
errs = {}
for p in parts:
    e, ae, an = stats(p)
    errs[p] = e
    t = img[p]["t0"][..., :3]
    print(f"| {p} | {ae[band].mean():.3g} | {an[band].mean():.3g} | {ae[band].mean() / an[band].mean():.2f} "
          f"| {e.mean(-1)[band].mean():+.3g} | {e.mean(-1)[band].sum() / t.mean(-1)[band].sum():+.3f} "
          f"| {np.abs(e)[frame].max():.4f} |")
# The whole as the bench measures it (R, G, B, A).
ea = np.abs(img["all"]["def"] - img["all"]["t0"]).mean(-1)
na = np.abs(img["all"]["t1"] - img["all"]["t0"]).mean(-1)
print(f"whole, RGBA as bench_defocus: band {ea[band].mean():.3g} against noise {na[band].mean():.3g} "
      f"({ea[band].mean() / na[band].mean():.2f}x), frame {ea[frame].mean():.3g}, frame max "
      f"{np.abs(img['all']['def'] - img['all']['t0'])[frame].max():.4f}")
resid = errs["all"] - sum(errs[p] for p in ("near", "mid", "far", "surfaces"))
print(f"additivity: |whole error - sum of the parts' errors| mean {np.abs(resid).mean(-1)[band].mean():.3g} "
      f"in the band; the parts' renders: |whole truth - sum| "
      f"{np.abs(img['all']['t0'][..., :3] - sum(img[p]['t0'][..., :3] for p in parts[:4])).mean(-1)[band].mean():.3g}")
# Where: the band's columns (mean over the band's pixels of each column).
print("columns with the largest mean |err| in the band, per part (column: |err|, signed):")
for p in parts:
    e, ae, _ = stats(p)
    col = np.array([ae[:, x][band[:, x]].mean() if band[:, x].any() else 0 for x in range(w)])
    sgn = np.array([e.mean(-1)[:, x][band[:, x]].mean() if band[:, x].any() else 0 for x in range(w)])
    top = np.argsort(col)[::-1][:6]
    print(f"  {p}: " + ", ".join(f"{x}: {col[x]:.2e} {sgn[x]:+.1e}" for x in sorted(top)))
np.savez_compressed(f"{d}/layers.npz", band=band, frame=frame,
                    **{f"err_{p}": errs[p] for p in parts},
                    **{f"truth_{p}": img[p]["t0"] for p in parts},
                    **{f"pin_{p}": img[p]["flat"] for p in parts})
