"""Tables of bench/run_indirect.sh: each indirect-light and environment-diffuse setting's error
against its reference and its time, from the flattened renders and deeprender's timing lines.
Usage: indirect_report.py WORK RUNS.tsv WxH REFERENCE_RAYS OUT.md"""
import re
import sys

import numpy as np
import OpenImageIO as oiio

work, runs_path, res, rays, out_path = sys.argv[1:6]


def rgb(name):
    buf = oiio.ImageBuf(f"{work}/{name}.flat.exr")
    spec = buf.spec()
    px = buf.get_pixels(oiio.FLOAT).reshape(spec.height, spec.width, spec.nchannels)
    idx = [spec.channelnames.index(c) for c in ("R", "G", "B")]
    return px[:, :, idx].astype(np.float64)


def seconds(line):
    user, system = re.match(r"cpu ([0-9.]+) ([0-9.]+)", line).groups()
    return float(user) + float(system)


runs = []
for row in open(runs_path):
    mode, name, args, line = row.rstrip("\n").split("\t")
    runs.append((mode, name, args, seconds(line)))
time_of = {name: t for _, name, _, t in runs}

out = [
    "# Indirect light: measured",
    "",
    f"bench/run_indirect.sh at {res}, 4 camera samples a pixel, one thread, every render deep "
    "(deeprender -o) and flattened with exrdeepflatten. Scene samples/scenes/bleed_box.json (a red "
    "box in a white room, one spot). Reference: one bounce path traced with "
    f"{rays} cosine-weighted rays a shading point (`--indirect path --indirect-samples {rays}`), "
    "in each visibility mode. *Mean error*: mean |render - reference| over R, G, B, over the mean "
    "indirect light of the reference (reference - `--indirect off`). *Energy*: the render's "
    "indirect light summed over the reference's, minus 1 (what the clamp removes). *Time*: "
    "deeprender's CPU seconds (user + system, one thread: setup, VPL tracing, render, writing), "
    "and over `--indirect off`'s. "
    "docs/indirect.md explains the methods.",
    "",
    "| mode | setting | mean error | energy | time s | time / off |",
    "|---|---|---:|---:|---:|---:|",
]
for mode in ("ray", "reyes"):
    ref, off = rgb(f"{mode}_ref"), rgb(f"{mode}_off")
    indirect = ref - off
    scale = indirect.mean()
    for m, name, args, t in runs:
        if m != mode or name.startswith("env_") or name.endswith("_off"):
            continue
        img = rgb(name)
        err = np.abs(img - ref).mean() / scale
        energy = (img - off).sum() / indirect.sum() - 1
        setting = args.replace("--indirect ", "").replace("--indirect-samples", "rays")
        if name.endswith("_ref"):
            setting += " (reference)"
        out.append(f"| {mode} | `{setting}` | {err:.4f} | {energy:+.4f} | {t:.2f} | "
                   f"{t / time_of[f'{mode}_off']:.2f} |")
    out.append(f"| {mode} | `off` | {np.abs(off - ref).mean() / scale:.4f} | -1 | "
               f"{time_of[f'{mode}_off']:.2f} | 1.00 |")

ref = rgb("env_ref")
out += [
    "",
    "## The environment's diffuse term",
    "",
    "The same room without the spot under samples/textures/sky.exr (a lat-long). Reference: the "
    "term from 1024 cosine-weighted directions a shading point (`--env-diffuse ray --env-rays "
    "1024`, unshadowed like every method here). *Mean error*: mean |render - reference| over the "
    "reference's mean; *p95*: the 95th percentile of |render - reference| / reference over pixels "
    "and channels.",
    "",
    "| setting | mean error | p95 | time s | time / sh |",
    "|---|---:|---:|---:|---:|",
]
for _, name, args, t in runs:
    if not name.startswith("env_"):
        continue
    img = rgb(name)
    err = np.abs(img - ref).mean() / ref.mean()
    p95 = np.percentile(np.abs(img - ref) / np.maximum(ref, 1e-6), 95)
    note = " (reference)" if name == "env_ref" else ""
    out.append(f"| `{args}`{note} | {err:.4f} | {p95:.4f} | {t:.2f} | "
               f"{t / time_of['env_sh']:.2f} |")
open(out_path, "w").write("\n".join(out) + "\n")
print("\n".join(out))
