#!/usr/bin/env python3
"""A QC check of deep files: report the pixels whose samples are unsorted, overlap in depth,
hold NaNs, or exceed a sample budget. Exit status 1 when any pixel fails.

    PYTHONPATH=build/python python3 samples/python/qc_check.py shot.exr --budget 64 [--json]

Everything is computed with numpy on the image's columns (no copy of the samples): the
samples of pixel p are offsets[p]:offsets[p+1] of every column.
- unsorted: some sample is in front of the one before it (by Z, ties by ZBack);
- overlapping: two samples whose depth ranges overlap, or that coincide (same Z and ZBack),
  ignoring masks, as OpenEXR's deepImageState defines it;
- nan: a NaN in Z, ZBack or any float channel;
- over budget: more samples than --budget.
"""

import argparse
import json
import sys

import numpy as np

import libdeep


def pixel_of_samples(image):
    """For every sample, the index of its pixel."""
    return np.repeat(np.arange(image.pixel_count), image.counts.ravel())


def unsorted_pixels(image, pixel):
    z, zb = image.z, image.zback
    same = pixel[1:] == pixel[:-1]
    back = (z[1:] < z[:-1]) | ((z[1:] == z[:-1]) & (zb[1:] < zb[:-1]))
    return np.unique(pixel[1:][same & back])


def overlapping_pixels(image, pixel):
    """Pixels where, in (Z, ZBack) order, a sample starts before an earlier one ends, or two
    coincide. The running maximum of ZBack within each pixel is taken on integer keys (pixel
    index, then rank of ZBack), so one np.maximum.accumulate covers every pixel at once."""
    z, zb = image.z.astype(np.float64), image.zback.astype(np.float64)
    n = len(z)
    if n < 2:
        return np.zeros(0, np.int64)
    order = np.lexsort((zb, z, pixel))
    p, z, zb = pixel[order], z[order], zb[order]
    rank = np.empty(n, np.int64)
    by_back = np.argsort(zb, kind="stable")
    rank[by_back] = np.arange(n)
    running = np.maximum.accumulate(p.astype(np.int64) * (n + 1) + rank)
    max_back = zb[by_back][running - p.astype(np.int64) * (n + 1)]
    same = p[1:] == p[:-1]
    starts_inside = z[1:] < max_back[:-1]
    coincide = (z[1:] == z[:-1]) & (zb[1:] == zb[:-1])
    return np.unique(p[1:][same & (starts_inside | coincide)])


def nan_pixels(image, pixel):
    bad = np.isnan(image.z) | np.isnan(image.zback)
    for c in image.channels:
        if c.type != "uint":
            bad |= np.isnan(image.channel(c.name))
    return np.unique(pixel[bad])


def check(image, budget=None):
    """{problem: array of pixel indices} for the four checks."""
    pixel = pixel_of_samples(image)
    report = {
        "unsorted": unsorted_pixels(image, pixel),
        "overlapping": overlapping_pixels(image, pixel),
        "nan": nan_pixels(image, pixel),
    }
    if budget is not None:
        report["over_budget"] = np.flatnonzero(image.counts.ravel() > budget)
    return report


def coordinates(image, pixels):
    x0, y0, _, _ = image.data_window
    return [(int(x0 + p % image.width), int(y0 + p // image.width)) for p in pixels]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", help="deep EXR files")
    parser.add_argument("--budget", type=int, help="most samples a pixel may have")
    parser.add_argument("--part", default="0", help="part index or name (default 0)")
    parser.add_argument("--json", action="store_true", help="one JSON object a file")
    parser.add_argument("--show", type=int, default=5, help="pixels listed a problem")
    args = parser.parse_args(argv)
    part = int(args.part) if args.part.isdigit() else args.part
    failed = False
    for path in args.files:
        try:
            image = libdeep.read(path, part)
        except libdeep.Error as e:
            print(f"qc_check: {e}", file=sys.stderr)
            failed = True
            continue
        report = check(image, args.budget)
        failed |= any(len(p) for p in report.values())
        if args.json:
            print(json.dumps({"file": path, **{k: {"pixels": len(v),
                                                   "first": coordinates(image, v[:args.show])}
                                               for k, v in report.items()}}))
            continue
        status = "ok" if not any(len(p) for p in report.values()) else "FAILED"
        print(f"{path}: {status} ({image.sample_count} samples in {image.pixel_count} pixels)")
        for problem, pixels in report.items():
            if len(pixels):
                where = ", ".join(f"({x}, {y})" for x, y in coordinates(image, pixels[:args.show]))
                print(f"  {problem}: {len(pixels)} pixel(s), e.g. {where}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
