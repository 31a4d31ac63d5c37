#!/usr/bin/python3
"""Flattened error of an approximate holdout against the exact one (docs/compositing.md).

    bench/holdout_error.py EXACT_FLAT APPROX_FLAT [OIIOTOOL_FLAT ...]

Each argument is a flat image, compared over the first one's display window (`exrdeepholdout ... --flat`, or `oiiotool ... --flatten`); the
first is the reference. Prints, per image after the first and per channel R G B A, the largest
absolute difference, the mean absolute difference over all pixels, and the share of pixels
whose largest channel difference is over 1e-3, 1e-2 and 1e-1. Uses OpenImageIO's Python module
and numpy (Debian's /usr/bin/python3).
"""
import sys

import numpy as np
import OpenImageIO as oiio


def load(path, roi=None):
    """The image's channels over `roi` (default its display window; 0 outside its data)."""
    buf = oiio.ImageBuf(path)
    if buf.has_error:
        sys.exit("holdout_error: cannot read %s: %s" % (path, buf.geterror()))
    spec = buf.spec()
    roi = roi or oiio.ROI(spec.full_x, spec.full_x + spec.full_width, spec.full_y,
                          spec.full_y + spec.full_height, 0, 1, 0, spec.nchannels)
    names = list(spec.channelnames)
    pixels = buf.get_pixels(oiio.FLOAT, oiio.ROI(roi.xbegin, roi.xend, roi.ybegin, roi.yend, 0, 1,
                                                  0, spec.nchannels))
    return {n: pixels[:, :, i].astype(np.float64) for i, n in enumerate(names)}, roi


ref, roi = load(sys.argv[1])
channels = [c for c in ("R", "G", "B", "A") if c in ref]
for path in sys.argv[2:]:
    img, _ = load(path, roi)
    diffs = np.stack([np.abs(img[c] - ref[c]) for c in channels])
    worst = diffs.max(axis=0)
    print(path)
    for c, d in zip(channels, diffs):
        print("  %s: max %.4g, mean %.4g" % (c, d.max(), d.mean()))
    print("  pixels over 1e-3 / 1e-2 / 1e-1: %.2f%% / %.2f%% / %.2f%% of %d" % tuple(
        [100.0 * (worst > t).mean() for t in (1e-3, 1e-2, 1e-1)] + [worst.size]))
