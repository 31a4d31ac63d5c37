#!/usr/bin/env python3
"""The far slab of the fog layers scene against 2D disk blurs (docs/defocus.md, "The far slab:
cause"): whether the deep defocus does what a blur of its input does, and whether the truth is a
blur of the pinhole image at 1x or at 2x.
   fog_far_blur_check.py DIR [RADIUS...]
DIR holds what bench/run_defocus_fog_layers.sh leaves (far_flat.exr, far_def.exr, far_t0.exr,
far_t1.exr, layers.npz from bench/fog_layers_report.py) and far_p2x.exr, the pinhole render at 2x:
   deeprender DIR/fog_far_pinhole.json --flat DIR/far_p2x.exr --resolution 320x180
A blur treats each pixel as a constant box: upsampled 8x (4x at 2x), convolved with a disk
anti-aliased 4 x 4 a fine cell, box-averaged back. Errors: mean |a - b| of R, G, B over the band."""
import sys

import numpy as np
import OpenImageIO as oiio


def read(path, scale=1):
    buf = oiio.ImageBuf(path)
    s = buf.spec()
    px = buf.get_pixels(oiio.FLOAT).reshape(s.height, s.width, s.nchannels)[..., :4].astype(np.float64)
    if scale > 1:
        h, w = s.height // scale, s.width // scale
        px = px.reshape(h, scale, w, scale, 4).mean(axis=(1, 3))
    return px


def blur(img, r, up):
    h, w, c = img.shape
    fine = np.repeat(np.repeat(img, up, 0), up, 1)
    rf = r * up
    n = int(np.ceil(rf)) + 1
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1]
    k = sum(((xx + (sx + 0.5) / 4 - 0.5) ** 2 + (yy + (sy + 0.5) / 4 - 0.5) ** 2 <= rf * rf).astype(float)
            for sy in range(4) for sx in range(4))
    k /= k.sum()
    pad = np.pad(fine, ((n, n), (n, n), (0, 0)), mode="edge")
    kernel = np.zeros(pad.shape[:2])
    kernel[:2 * n + 1, :2 * n + 1] = k
    fk = np.fft.rfft2(kernel)
    out = np.stack([np.fft.irfft2(np.fft.rfft2(pad[..., i]) * fk, s=pad.shape[:2]) for i in range(c)], -1)
    out = out[2 * n:2 * n + h * up, 2 * n:2 * n + w * up]
    return out.reshape(h, up, w, up, c).mean(axis=(1, 3))


d = sys.argv[1]
radii = [float(r) for r in sys.argv[2:]] or [1.2, 1.25, 1.29, 1.338, 1.38]
band = np.load(f"{d}/layers.npz")["band"]
err = lambda a, b: np.abs(a - b)[..., :3].mean(-1)[band].mean()
t0, t1 = read(f"{d}/far_t0.exr", 2), read(f"{d}/far_t1.exr", 2)
flat, deep, p2x = read(f"{d}/far_flat.exr"), read(f"{d}/far_def.exr"), read(f"{d}/far_p2x.exr")
noise = err(t0, t1)
print(f"truth's noise {noise:.3g}; deep defocus vs truth {err(deep, t0):.3g} ({err(deep, t0) / noise:.2f}x)")
print("| CoC px | 1x input blurred vs truth | 2x pinhole blurred vs truth | deep defocus vs 1x blur |")
print("|---:|---:|---:|---:|")
for r in radii:
    b1 = blur(flat, r, 8)
    b2 = blur(p2x, 2 * r, 4)
    b2 = b2.reshape(b2.shape[0] // 2, 2, b2.shape[1] // 2, 2, 4).mean(axis=(1, 3))
    print(f"| {r:g} | {err(b1, t0):.3g} ({err(b1, t0) / noise:.2f}x) | {err(b2, t0):.3g} "
          f"({err(b2, t0) / noise:.2f}x) | {err(deep, b1):.3g} |")
