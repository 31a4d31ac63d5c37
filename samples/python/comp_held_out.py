#!/usr/bin/env python3
"""Merge the three Weta passes with one of them held out, flatten with a Gaussian filter, and
write a display-referred PNG (through OpenImageIO's Python module), or a float EXR.

    PYTHONPATH=build/python python3 samples/python/comp_held_out.py \\
        ../shared/data/openexr-images comp.png --holdout Balls

The held-out pass is merged as a matte: it cuts the other passes out wherever it lies in front
of them and shows nothing itself (exrdeepmerge --matte). The PNG covers the display window,
unpremultiplied and sRGB encoded, as exrdeepflatten writes one; an output ending in .exr is
written by the library (libdeep.write_flat: linear, premultiplied, both windows).
"""

import argparse
import pathlib
import sys

import numpy as np
import OpenImageIO as oiio

import libdeep

PASSES = ("Balls", "Leaves", "Trunks")


def composite(folder, held_out, filter="gaussian"):
    """The flattened RGBA of the passes in `folder`, `held_out` merged as a matte."""
    images = {name: libdeep.read(pathlib.Path(folder) / f"LowResLeftView_{name}.exr")
              for name in PASSES}
    shown = [images[name] for name in PASSES if name != held_out]
    merged = libdeep.merge(shown, mattes=[images[held_out]])
    return libdeep.flatten(merged, filter=filter, channels=["R", "G", "B", "A"], depth=False)


def write_png(path, flat):
    """The display window of `flat` as an 8-bit sRGB PNG (transparent outside the data window)."""
    x0, y0, x1, y1 = flat.data_window
    spec = oiio.ImageSpec(flat.width, flat.height, 4, oiio.FLOAT)
    spec.x, spec.y = x0, y0
    dx0, dy0, dx1, dy1 = flat.display_window
    spec.full_x, spec.full_y = dx0, dy0
    spec.full_width, spec.full_height = dx1 - dx0 + 1, dy1 - dy0 + 1
    spec.channelnames = ("R", "G", "B", "A")
    spec.alpha_channel = 3
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(buf.roi, np.ascontiguousarray(flat.to_array(["R", "G", "B", "A"])))
    framed = oiio.ImageBufAlgo.crop(buf, oiio.ROI(dx0, dx1 + 1, dy0, dy1 + 1, 0, 1, 0, 4))
    display = oiio.ImageBuf()
    if not oiio.ImageBufAlgo.colorconvert(display, framed, "linear", "sRGB", True):
        raise RuntimeError(oiio.geterror())
    display.set_write_format(oiio.UINT8)
    if not display.write(str(path)):
        raise RuntimeError(display.geterror())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", help="folder holding LowResLeftView_{Balls,Leaves,Trunks}.exr")
    parser.add_argument("output", help="PNG (or .exr) to write")
    parser.add_argument("--holdout", choices=PASSES, default="Balls", help="pass held out")
    args = parser.parse_args(argv)
    try:
        flat = composite(args.folder, args.holdout)
        if args.output.lower().endswith(".exr"):
            libdeep.write_flat(args.output, flat)
        else:
            write_png(args.output, flat)
    except libdeep.Error as e:
        sys.exit(f"comp_held_out: {e}")
    print(f"{args.output}: {flat.width}x{flat.height} data window, {args.holdout} held out")


if __name__ == "__main__":
    main()
