#!/usr/bin/python3
"""Where a baked holdout's output volume comes from, on a few rows (docs/compositing.md).

    bench/holdout_volume.py SRC HOLDOUT RESULT [Y0 Y1]     (default rows 100-102)

RESULT is `exrdeepholdout SRC HOLDOUT -o RESULT`. Prints samples a pixel of SRC and RESULT, the
result's share of volume samples and of partial masks, its distinct depth ranges a pixel, and
what could be joined exactly: samples of one depth range and pixel whose alpha and red agree to
1e-5, volume pieces continued in the next depth range (same mask) with the same density and
colour per alpha to 1e-4, samples in front of the holdout's first sample with alpha > 0.
Uses OpenImageIO's Python module (Debian's /usr/bin/python3).
"""
import math
import struct
import sys
from collections import defaultdict

import OpenImageIO as oiio


def rows(path, y0, y1):
    inp = oiio.ImageInput.open(path)
    if not inp:
        sys.exit("holdout_volume: cannot open " + path)
    spec = inp.spec()
    data = inp.read_native_deep_scanlines(0, 0, y0, y1, 0, 0, spec.nchannels)
    return data, list(spec.channelnames)


def samples(data, names, p):
    col = {n: names.index(n) for n in ("Z", "ZBack", "A", "R") if n in names}
    m = [names.index(n) for n in ("deepabuf.sp1", "deepabuf.sp2") if n in names]
    for s in range(data.samples(p)):
        v = {n: data.deep_value(p, c, s) for n, c in col.items()}
        v["mask"] = tuple(struct.unpack("I", struct.pack("f", data.deep_value(p, c, s)))[0] for c in m)
        yield v


def main():
    if len(sys.argv) not in (4, 6):
        sys.exit(__doc__)
    src, hold, res = sys.argv[1:4]
    y0, y1 = (int(sys.argv[4]), int(sys.argv[5]) + 1) if len(sys.argv) == 6 else (100, 103)
    s, sn = rows(src, y0, y1)
    h, hn = rows(hold, y0, y1)
    r, rn = rows(res, y0, y1)
    full = {(0, 0), (0xFFFFFFFF, 0xFFFFFFFF), ()}
    total = vol = partial = ranges = alike = pieces = continued = front = 0
    for p in range(r.pixels):
        out = list(samples(r, rn, p))
        fronts = [v["Z"] for v in samples(h, hn, p) if v["A"] > 0]
        first = min(fronts) if fronts else math.inf
        by_range = defaultdict(list)
        by_front = defaultdict(list)
        for v in out:
            total += 1
            vol += v["ZBack"] > v["Z"]
            partial += v["mask"] not in full
            front += v["ZBack"] <= first
            by_range[(v["Z"], v["ZBack"])].append(v)
            by_front[(v["Z"], v["mask"])].append(v)
        ranges += len(by_range)
        for group in by_range.values():
            kept = []
            for v in group:
                if any(abs(v["A"] - k["A"]) <= 1e-5 * abs(v["A"]) and
                       abs(v["R"] - k["R"]) <= 1e-5 * abs(v["R"]) for k in kept):
                    alike += 1
                else:
                    kept.append(v)

        def density(v):
            return -math.log1p(-v["A"]) / (v["ZBack"] - v["Z"])
        for v in out:
            if not (v["ZBack"] > v["Z"] and 0 < v["A"] < 1):
                continue
            pieces += 1
            for w in by_front.get((v["ZBack"], v["mask"]), []):
                if w["ZBack"] > w["Z"] and 0 < w["A"] < 1 and \
                        abs(density(v) - density(w)) <= 1e-4 * density(v) and \
                        abs(v["R"] / v["A"] - w["R"] / w["A"]) <= 1e-4 * abs(v["R"] / v["A"]) + 1e-12:
                    continued += 1
                    break
    src_total = sum(s.samples(p) for p in range(s.pixels))
    px = r.pixels
    print("rows %d-%d: source %.2f samples a pixel, result %.2f" % (y0, y1 - 1, src_total / px, total / px))
    print("result: volume samples %.1f%%, partial masks %.1f%%, %.1f depth ranges a pixel" % (
        100 * vol / total, 100 * partial / total, ranges / px))
    print("joinable: alike in one depth range %d (%.3f%%), volume pieces continued %d of %d (%.3f%%), "
          "in front of the holdout %d (%.2f%%)" % (alike, 100 * alike / total, continued, pieces,
                                                   100 * continued / max(pieces, 1), front, 100 * front / total))


if __name__ == "__main__":
    main()
