#!/usr/bin/env python3
"""samples/comp/holdout-defocus.json through the libdeep module, for one frame: the render held
out by the set, merged with it, collapsed (recommended preset), defocused (50 mm, f/2.8, focused
at 6) and flattened to an sRGB PNG. Run by deepfarm as a "python" comp step
(samples/comp/holdout-defocus-python.json), or by hand:
    PYTHONPATH=build/python python3 samples/comp/holdout-defocus.py --prefix comp/py.0001 \\
        --frame 0001 --threads 1 render=frames/frame.0001.exr set=set/frame.0001.exr
It writes PREFIX.held.exr, PREFIX.comp.exr, PREFIX.small.exr, PREFIX.dof.exr, PREFIX.final.png.
"""
import argparse
import pathlib
import sys

import libdeep

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python"))
from comp_held_out import write_png  # noqa: E402  (the PNG writer exrdeepflatten matches)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--prefix", required=True, help="outputs' path up to .KIND.EXT")
    parser.add_argument("--frame", required=True, help="the frame's label")
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("elements", nargs="+", help="NAME=FILE: render, set")
    args = parser.parse_args(argv)
    files = dict(e.split("=", 1) for e in args.elements)
    t = args.threads
    try:
        render, set_ = libdeep.read(files["render"]), libdeep.read(files["set"])
        held = libdeep.holdout(render, set_, threads=t)
        libdeep.write(f"{args.prefix}.held.exr", held, threads=t)
        comp = libdeep.merge([held, set_], threads=t)
        libdeep.write(f"{args.prefix}.comp.exr", comp, threads=t)
        small, _ = libdeep.collapse(comp, preset="recommended", threads=t)
        libdeep.write(f"{args.prefix}.small.exr", small, threads=t)
        camera, _ = libdeep.DefocusCamera.from_header(small)
        camera.focal_length_mm, camera.f_stop, camera.focus_distance = 50, 2.8, 6
        dof = libdeep.defocus(small, camera, threads=t)
        libdeep.write(f"{args.prefix}.dof.exr", dof, threads=t)
        flat = libdeep.flatten(dof, channels=["R", "G", "B", "A"], depth=False, threads=t)
        write_png(f"{args.prefix}.final.png", flat)
    except (libdeep.Error, KeyError) as e:
        sys.exit(f"holdout-defocus.py: frame {args.frame}: {e}")


if __name__ == "__main__":
    main()
