#!/usr/bin/env python3
"""What the Python layer costs (not a test; docs/python.md quotes its figures).

1. libdeep.read + libdeep.flatten of the heavy benchmark file (bench_flatten's
   masked_overlapping scene: 1024x576, 8 samples a pixel, partial masks, intersecting hard
   surfaces and volumes, written by `bench_read_flatten --make`), beside the same two calls
   from C++ (bench_read_flatten), repetitions interleaved so that both see the same load;
2. image.pixel(x, y) over every pixel of a 1024x576 image (LowResLeftView_Leaves), bare and
   with one column read, and records() (a structured copy).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py build [--reps 7]
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("build", help="build folder (bin/bench_read_flatten, python/)")
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--data", default=None, help="shared data folder (default ../shared/data)")
    args = parser.parse_args()
    build = pathlib.Path(args.build).resolve()
    sys.path.insert(0, str(build / "python"))
    import libdeep

    root = pathlib.Path(__file__).resolve().parents[1]
    data = pathlib.Path(args.data) if args.data else root.parent / "shared" / "data"
    driver = build / "bin" / "bench_read_flatten"
    heavy = build / "bench" / "masked_overlapping.exr"
    if not heavy.exists():
        heavy.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run([driver, "--make", heavy], check=True)

    cpp_read, cpp_flat, py_read, py_flat = [], [], [], []
    for _ in range(args.reps):
        out = subprocess.run([driver, heavy, "1", str(args.threads)], check=True,
                             capture_output=True, text=True).stdout.split()
        cpp_read.append(float(out[0]))
        cpp_flat.append(float(out[1]))
        t0 = time.perf_counter()
        image = libdeep.read(heavy, threads=args.threads)
        t1 = time.perf_counter()
        libdeep.flatten(image, threads=args.threads)
        t2 = time.perf_counter()
        py_read.append(1000 * (t1 - t0))
        py_flat.append(1000 * (t2 - t1))
        del image

    med = statistics.median
    print(f"# {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}, "
          f"{args.reps} interleaved repetitions, threads={args.threads}, medians")
    print(f"heavy file: {heavy.name}, {image_samples(libdeep, heavy)} samples")
    print("| step | C++ ms | Python ms | Python / C++ |")
    print("|---|---|---|---|")
    for name, c, p in (("read", cpp_read, py_read), ("flatten", cpp_flat, py_flat),
                       ("read + flatten", [a + b for a, b in zip(cpp_read, cpp_flat)],
                        [a + b for a, b in zip(py_read, py_flat)])):
        print(f"| {name} | {med(c):.1f} | {med(p):.1f} | {med(p) / med(c):.3f} |")

    leaves = libdeep.read(data / "openexr-images" / "LowResLeftView_Leaves.exr")
    x0, y0, x1, y1 = leaves.data_window
    pixel = leaves.pixel

    def every_pixel(touch):
        t0 = time.perf_counter()
        n = 0
        for y in range(y0, y1 + 1):
            for x in range(x0, x1 + 1):
                n += touch(pixel(x, y))
        return time.perf_counter() - t0, n

    print()
    print(f"pixel(x, y) over {leaves.width}x{leaves.height} = {leaves.pixel_count} pixels "
          f"({leaves.sample_count} samples):")
    print("| access | seconds | us a pixel |")
    print("|---|---|---|")
    for label, touch in (("pixel(x, y)", lambda p: 1),
                         ("pixel(x, y).z (a view)", lambda p: len(p.z)),
                         ("pixel(x, y).records() (a copy)", lambda p: len(p.records()))):
        seconds = min(every_pixel(touch)[0] for _ in range(3))
        print(f"| {label} | {seconds:.2f} | {1e6 * seconds / leaves.pixel_count:.2f} |")


def image_samples(libdeep, path):
    return libdeep.read_sample_counts(path)[0].sum()


if __name__ == "__main__":
    main()
