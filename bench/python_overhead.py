#!/usr/bin/env python3
"""What the Python layer costs (not a test; docs/python.md quotes its figures).

1. libdeep.read + libdeep.flatten of the heavy benchmark file (bench_flatten's
   masked_overlapping scene: 1024x576, 8 samples a pixel, partial masks, intersecting hard
   surfaces and volumes, written by `bench_read_flatten --make`), beside the same two calls
   from C++ (bench_read_flatten). Rounds alternate C++ and Python so that both see the same
   load; each side is timed warm (the C++ driver runs the calls twice a process and the second
   run counts; Python's first round is not counted). Wall-clock time, and the process CPU time
   (user + system of every thread), which on a shared machine other processes do not inflate.
2. image.pixel(x, y) over every pixel of a 1024x576 image (LowResLeftView_Leaves), bare and
   with one column read, and records() (a structured copy).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py build [--reps 7] [--threads 1]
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
    parser.add_argument("--reps", type=int, default=7, help="rounds counted")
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

    rows = {key: [] for key in ("cpp_read", "cpp_flat", "cpp_read_cpu", "cpp_flat_cpu",
                                "py_read", "py_flat", "py_read_cpu", "py_flat_cpu")}
    for round_ in range(args.reps + 1):
        out = subprocess.run([driver, heavy, "2", str(args.threads)], check=True,
                             capture_output=True, text=True).stdout.splitlines()[-1].split()
        w0, c0 = time.perf_counter(), time.process_time()
        image = libdeep.read(heavy, threads=args.threads)
        w1, c1 = time.perf_counter(), time.process_time()
        libdeep.flatten(image, threads=args.threads)
        w2, c2 = time.perf_counter(), time.process_time()
        del image
        if round_ == 0:
            continue
        for key, value in zip(("cpp_read", "cpp_flat", "cpp_read_cpu", "cpp_flat_cpu"), out):
            rows[key].append(float(value))
        rows["py_read"].append(1e3 * (w1 - w0))
        rows["py_flat"].append(1e3 * (w2 - w1))
        rows["py_read_cpu"].append(1e3 * (c1 - c0))
        rows["py_flat_cpu"].append(1e3 * (c2 - c1))

    med = statistics.median
    print(f"# {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end, "
          f"{args.reps} rounds, threads={args.threads}, medians")
    print(f"heavy file: {heavy.name}, {libdeep.read_sample_counts(heavy)[0].sum()} samples")
    print("| step | C++ ms | Python ms | Python / C++ | C++ CPU ms | Python CPU ms | CPU ratio |")
    print("|---|---|---|---|---|---|---|")
    both = lambda a, b: [x + y for x, y in zip(rows[a], rows[b])]  # noqa: E731
    for name, c, p, cc, pc in (
            ("read", rows["cpp_read"], rows["py_read"], rows["cpp_read_cpu"], rows["py_read_cpu"]),
            ("flatten", rows["cpp_flat"], rows["py_flat"], rows["cpp_flat_cpu"],
             rows["py_flat_cpu"]),
            ("read + flatten", both("cpp_read", "cpp_flat"), both("py_read", "py_flat"),
             both("cpp_read_cpu", "cpp_flat_cpu"), both("py_read_cpu", "py_flat_cpu"))):
        print(f"| {name} | {med(c):.1f} | {med(p):.1f} | {med(p) / med(c):.3f} | "
              f"{med(cc):.1f} | {med(pc):.1f} | {med(pc) / med(cc):.3f} |")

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
          f"({leaves.sample_count} samples), best of 3:")
    print("| access | seconds | us a pixel |")
    print("|---|---|---|")
    for label, touch in (("pixel(x, y)", lambda p: 1),
                         ("pixel(x, y).z (a view)", lambda p: len(p.z)),
                         ("pixel(x, y).records() (a copy)", lambda p: len(p.records()))):
        seconds = min(every_pixel(touch)[0] for _ in range(3))
        print(f"| {label} | {seconds:.2f} | {1e6 * seconds / leaves.pixel_count:.2f} |")


if __name__ == "__main__":
    main()
