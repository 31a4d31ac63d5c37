#!/usr/bin/python3
"""Why vertex-shaded highlights narrower than a micropolygon do not converge with the rate.

A model of the chrome ball's highlight in normal space: the small-angle GGX lobe
alpha^2 / (pi (r^2 + alpha^2)^2), which integrates to 1, shaded at the vertices of a square grid
of spacing h (the normal angle between neighbouring micropolygon vertices) and interpolated, so
the energy is the sum of the vertex values times h^2. For 64 random offsets of the grid against
the lobe's peak it prints the range of that energy with the lobe point-sampled (K = 0), widened
(alpha^2 + K h^2, the renderer's --specular-aa) and averaged over each vertex's h x h share of
normals (--specular-filter footprint). h is 0.035 radians at rate 0.1 (the chrome ball at 160x90)
and scales with the square root of the rate.
Usage: /usr/bin/python3 bench/specular_grid_model.py [ALPHA]   (default 0.0064)
"""
import sys

import numpy as np


def lobe(x, y, a):
    return a * a / (np.pi * (x * x + y * y + a * a) ** 2)


def corner(x, y, a):
    # Integral of the lobe over [0, x] x [0, y], signed by the quadrant.
    ax, ay, c2 = np.abs(x), np.abs(y), a * a
    sx, sy = np.sqrt(ax * ax + c2), np.sqrt(ay * ay + c2)
    v = (ax / sx * np.arctan(ay / sx) + ay / sy * np.arctan(ax / sy)) / (2 * np.pi)
    return np.sign(x) * np.sign(y) * v


def box_mean(cx, cy, h, a):
    x0, x1, y0, y1 = cx - h / 2, cx + h / 2, cy - h / 2, cy + h / 2
    return (corner(x1, y1, a) - corner(x0, y1, a) - corner(x1, y0, a) + corner(x0, y0, a)) / (h * h)


def main():
    alpha = float(sys.argv[1]) if len(sys.argv) > 1 else 0.0064
    rng = np.random.default_rng(1)
    print("rate\th/alpha\tK=0\tK=1/6\tK=1\tfootprint")
    for rate in (1, 0.5, 0.25, 0.1, 0.05, 0.01):
        h = 0.035 * np.sqrt(rate / 0.1)
        g = np.arange(-int(np.ceil(1.0 / h)), int(np.ceil(1.0 / h)) + 1) * h
        X, Y = np.meshgrid(g, g)
        offsets = rng.uniform(0, h, (64, 2))
        cells = []
        for k in (0, 1 / 6, 1):
            e = [lobe(X + ox, Y + oy, np.sqrt(alpha**2 + k * h * h)).sum() * h * h for ox, oy in offsets]
            cells.append(f"{min(e):.3f}-{max(e):.3f}")
        e = [box_mean(X + ox, Y + oy, h, alpha).sum() * h * h for ox, oy in offsets]
        cells.append(f"{min(e):.3f}-{max(e):.3f}")
        print(f"{rate}\t{h / alpha:.2f}\t" + "\t".join(cells))


if __name__ == "__main__":
    main()
