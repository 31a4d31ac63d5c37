#!/usr/bin/env python3
"""Measures every speed/accuracy knob on one clock for the trade report (bench/trades_report.py):
    trades_measure.py BIN_DIR OUT.jsonl [--scale S] [--families a,b,...] [--work DIR] [--commit C]
Each setting runs with --threads 1 for the CPU seconds (user + system of the process, from
getrusage; repeated up to 0.5 s and averaged) and with --threads 0 for the wall seconds on all
cores. Its output is flattened (analytic,
box) and compared with the reference of its scene: mean and max of |difference| over every pixel
and RGBA channel. --scale multiplies the renderer's resolutions (1: the sizes below). Each row
names the commit the binaries were built from (--commit, or the repository's HEAD)."""
import argparse, json, os, re, resource, shutil, subprocess, sys, tempfile, time

import numpy as np
import OpenImageIO as oiio

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DATA = os.environ.get("DEEP_SHARED_DATA", "/work/shared/data")
SCENES = os.path.join(ROOT, "samples", "scenes")


def run(argv, threads):
    """Runs argv with --threads; returns (CPU seconds of the process, wall seconds, stdout)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(argv + ["--threads", str(threads)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    out, err = p.communicate()
    wall = time.perf_counter() - t0
    # communicate() reaped the child; its rusage is in the children's totals.
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)}: exit {p.returncode}: {err.strip()}")
    return wall, out


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)  # microseconds, not clock ticks
    return r.ru_utime + r.ru_stime


def timed(argv, threads, least=0.5, most=20):
    """CPU and wall seconds of one run of argv, the mean of as many runs as make `least` CPU
    seconds (at most `most`), so that small files are not lost in the clock's resolution."""
    cpu = wall = 0.0
    for n in range(1, most + 1):
        before = children_cpu()
        w, out = run(argv, threads)
        cpu += children_cpu() - before
        wall += w
        if cpu >= least:
            break
    return cpu / n, wall / n, out


def read_rgba(path):
    img = oiio.ImageInput.open(path)
    if img is None:
        raise RuntimeError(f"{path}: cannot read")
    spec = img.spec()
    px = img.read_image(format="float")
    img.close()
    names = list(spec.channelnames)
    return np.stack([px[..., names.index(c)] for c in ("R", "G", "B", "A")], axis=-1)


class Bench:
    def __init__(self, bin_dir, work):
        self.bin, self.work, self.count = bin_dir, work, 0

    def tool(self, name):
        return os.path.join(self.bin, name)

    def flat(self, deep_exr):
        out = deep_exr[:-4] + ".flat.exr"
        subprocess.run([self.tool("exrdeepflatten"), deep_exr, "-o", out, "--no-depth", "--force",
                        "--quiet"], check=True)
        return out

    def output(self, tag):
        self.count += 1
        return os.path.join(self.work, f"{self.count:03d}_{re.sub('[^A-Za-z0-9]+', '_', tag)}.exr")


def error(a, b):
    d = np.abs(read_rgba(a) - read_rgba(b))
    return float(d.mean()), float(d.max())


# --- what is measured -------------------------------------------------------------------------
# A family: a list of (scene label, how to run one setting, the reference, the settings).
# A setting: (label, extra arguments, marks). The marks name the presets whose value of this knob
# the setting is (tools/deeprender/quality_preset.h, the tools' --quality): keep them in step.

RENDER_REFERENCE = ["--samples", "64", "--ao-samples", "16", "--collapse", "exact"]
RENDER_REFERENCE_TEXT = ("deeprender at 64 camera samples a pixel (one a subpixel, the most it "
                         "takes), 16 AO rays a shading point (1,024 a pixel), shadow rays, analytic "
                         "media, exact collapse")


def render_scenes(scale):
    def res(w, h):
        return f"{max(8, round(w * scale))}x{max(8, round(h * scale))}"
    return {"everything": ("everything.json", res(96, 54)), "pbr_sweep": ("pbr_sweep.json", res(96, 54)),
            "fog_spot": ("fog_spot.json", res(96, 54)),
            # The presets at a larger size: the start-up (libraries, scene, textures) is shared.
            "everything_large": ("everything.json", res(160, 90)), "fog_spot_large": ("fog_spot.json", res(160, 90))}


SAMPLES = [("1", ["--samples", "1"], []), ("4", ["--samples", "4"], ["draft"]),
           ("16", ["--samples", "16"], ["preview"]), ("64", [], ["default", "final"])]
AO = [("ray 1 a sample", [], ["default", "final", "preview", "draft"]), ("ray 2", ["--ao-samples", "2"], []),
      ("ray 4", ["--ao-samples", "4"], []),
      # HBAO's buffer at --hbao-texels 1 (pixel resolution, its default), 2 or 4 texels a pixel side.
      ("hbao 8x8 1t", ["--ao", "hbao"], []),
      ("hbao 4x4 1t", ["--ao", "hbao", "--hbao-directions", "4", "--hbao-steps", "4"], []),
      ("hbao 16x16 1t", ["--ao", "hbao", "--hbao-directions", "16", "--hbao-steps", "16"], []),
      ("hbao 8x8 2t", ["--ao", "hbao", "--hbao-texels", "2"], []),
      ("hbao 8x8 4t", ["--ao", "hbao", "--hbao-texels", "4"], []), ("off", ["--ao", "off"], [])]
SHADOWS = [("rays", [], ["default", "final", "preview"]),
           ("map 256", ["--shadows", "map", "--shadow-map-res", "256"], ["draft"]),
           ("map 512", ["--shadows", "map", "--shadow-map-res", "512"], []),
           ("map 1024", ["--shadows", "map", "--shadow-map-res", "1024"], []),
           ("map 2048", ["--shadows", "map", "--shadow-map-res", "2048"], [])]
VOLUME = [("analytic", [], ["default", "final", "preview"]),
          ("hybrid 10", ["--volume-method", "hybrid", "--volume-steps", "10"], []),
          ("hybrid 100", ["--volume-method", "hybrid"], []),
          ("march 8", ["--volume-method", "march", "--volume-steps", "8"], ["draft"]),
          ("march 32", ["--volume-method", "march", "--volume-steps", "32"], []),
          ("march 100", ["--volume-method", "march"], []),
          ("march 300", ["--volume-method", "march", "--volume-steps", "300"], [])]
RENDER_COLLAPSE = [("exact", ["--collapse", "exact"], []),
                   ("recommended", [], ["default", "final", "preview"]),
                   ("depth tol 0.05", ["--depth-tolerance", "0.05"], ["draft"]),
                   ("K 16", ["--max-samples", "16"], []), ("K 4", ["--max-samples", "4"], [])]
# Micropolygon (reyes) mode at each shading rate (micropolygon area in pixels; 1 the default),
# with its default specular filter (sample: the lights' specular at the camera samples) and with
# --specular-filter widen (at the vertices, --specular-aa 1/6), beside ray mode at 64 samples
# (the renderer's default, the comparison; no marks of its own here).
SHADING_RATE = ([(f"reyes {r}", ["--mode", "reyes", "--shading-rate", r], ["default"] if r == "1" else [])
                 for r in ("4", "2", "1", "0.5", "0.25")]
                + [(f"widen {r}", ["--mode", "reyes", "--shading-rate", r, "--specular-filter", "widen"], [])
                   for r in ("4", "1", "0.25")]
                + [("ray 64", [], [])])
PRESETS = [("today's default", [], ["default"]), ("--quality final", ["--quality", "final"], ["final"]),
           ("--quality preview", ["--quality", "preview"], ["preview"]),
           ("--quality draft", ["--quality", "draft"], ["draft"])]
FLATTEN = [("analytic", [], ["default", "final", "preview"]),
           ("numeric 1", ["--mode", "numeric", "--steps", "1"], ["draft"]),
           ("numeric 2", ["--mode", "numeric", "--steps", "2"], []),
           ("numeric 4", ["--mode", "numeric", "--steps", "4"], []),
           ("numeric 16", ["--mode", "numeric", "--steps", "16"], [])]
COLLAPSE = [("exact", [], ["default", "final"]),
            ("recommended", ["--preset", "recommended"], ["preview"]),
            ("recommended K 8", ["--preset", "recommended", "--max-samples", "8"], []),
            ("recommended K 4", ["--preset", "recommended", "--max-samples", "4"], ["draft"]),
            ("recommended K 2", ["--preset", "recommended", "--max-samples", "2"], [])]
DEFOCUS = [("gather", ["--method", "gather"], ["draft"]), ("scatter 1", ["--quality", "1"], []),
           ("scatter 2", ["--quality", "2"], ["preview"]), ("scatter 4", ["--quality", "4"], []),
           ("scatter 8", [], ["default", "final"])]


def measure_render(b, family, scene_file, res, settings, emit):
    scene = os.path.join(SCENES, scene_file)
    base = [b.tool("deeprender"), scene, "--resolution", res, "--force", "--quiet"]
    ref = b.output("ref")
    run(base + RENDER_REFERENCE + ["-o", ref], 0)
    ref2 = b.output("ref_seed")
    run(base + RENDER_REFERENCE + ["--seed", "7", "-o", ref2], 0)
    ref_flat, noise = b.flat(ref), error(b.flat(ref), b.flat(ref2))[0]
    # What every setting pays before the first pixel: loading, the scene, its textures.
    startup, _, _ = timed(base[:2] + ["--resolution", "1x1", "--samples", "1", "--force", "--quiet",
                                      "-o", b.output("startup")], 1)
    for label, args, marks in settings:
        out = b.output(label)
        cpu, _, _ = timed(base + args + ["-o", out], 1)
        _, wall, _ = timed(base + args + ["-o", out], 0)
        mean, mx = error(b.flat(out), ref_flat)
        emit(family, f"{scene_file} {res}", label, cpu, wall, mean, mx, RENDER_REFERENCE_TEXT, noise, marks,
             startup=startup)


def measure_file_tool(b, family, tool, inp, settings, emit, reference, reference_text, flat_out):
    """A tool on a file: reference = the reference arguments' output, deterministic (noise 0)."""
    base = [b.tool(tool), inp, "--force", "--quiet"]
    ref = b.output("ref")
    run(base + reference + ["-o", ref], 0)
    ref_flat = ref if flat_out else b.flat(ref)
    for label, args, marks in settings:
        out = b.output(label)
        cpu, _, log = timed(base + args + ["-o", out], 1)
        _, wall, _ = timed(base + args + ["-o", out], 0)
        mean, mx = error(out if flat_out else b.flat(out), ref_flat)
        extra = ""
        m = re.search(r"samples:\s+\d+ -> \d+ \(([0-9.]+%)\)", log)
        if m:
            extra = f"samples kept {m.group(1)}"
        emit(family, os.path.basename(inp), label, cpu, wall, mean, mx, reference_text, 0.0, marks, extra)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin")
    ap.add_argument("out")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--families", default="samples,ao,shadows,volume,render-collapse,shading-rate,presets,flatten,collapse,defocus")
    ap.add_argument("--commit", help="the commit the binaries were built from (default: the repository's HEAD)")
    ap.add_argument("--work")
    a = ap.parse_args()
    families = a.families.split(",")
    work = a.work or tempfile.mkdtemp(prefix="trades_")
    os.makedirs(work, exist_ok=True)
    b = Bench(a.bin, work)
    threads = os.cpu_count()
    commit = a.commit or subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                                        text=True).stdout.strip()
    out = open(a.out, "w")

    def emit(family, scene, setting, cpu, wall, mean, mx, ref, noise, marks, extra="", startup=None):
        row = dict(family=family, scene=scene, setting=setting, cpu=round(cpu, 4), wall=round(wall, 4),
                   threads=threads, error=mean, error_max=mx, reference=ref, reference_noise=noise,
                   marks=marks, extra=extra, commit=commit)
        if startup is not None:
            row["startup_cpu"] = round(startup, 4)
        out.write(json.dumps(row) + "\n")
        out.flush()
        print(f"{family:16s} {scene:28s} {setting:22s} cpu {cpu:8.3f}  wall {wall:7.3f}  "
              f"mean {mean:.3g}  max {mx:.3g}", flush=True)

    sc = render_scenes(a.scale)
    plan = {"samples": [("everything", SAMPLES), ("pbr_sweep", SAMPLES)],
            "ao": [("everything", AO), ("pbr_sweep", AO)],
            "shadows": [("everything", SHADOWS), ("pbr_sweep", SHADOWS)],
            "volume": [("everything", VOLUME), ("fog_spot", VOLUME)],
            "render-collapse": [("everything", RENDER_COLLAPSE), ("fog_spot", RENDER_COLLAPSE)],
            "shading-rate": [("everything", SHADING_RATE), ("pbr_sweep", SHADING_RATE)],
            "presets": [("everything_large", PRESETS), ("fog_spot_large", PRESETS)]}
    for family in families:
        if family in plan:
            for key, settings in plan[family]:
                measure_render(b, family, *sc[key], settings, emit)
    # The file tools: two production files and one render of everything.json.
    render_file = os.path.join(work, "everything_render.exr")
    if any(f in families for f in ("flatten", "collapse", "defocus")):
        run([b.tool("deeprender"), os.path.join(SCENES, "everything.json"), "--resolution",
             sc["everything"][1], "-o", render_file, "--force", "--quiet"], 0)
    files = [os.path.join(DATA, "openexr-images", "LowResLeftView_Leaves.exr"),
             os.path.join(DATA, "opendcx", "dcx_random.exr"), render_file]
    files = [f for f in files if os.path.exists(f)]
    if "flatten" in families:
        for f in files:
            measure_file_tool(b, "flatten", "exrdeepflatten", f, FLATTEN, emit, ["--no-depth"],
                              "the analytic flatten (exact; noise 0)", True)
    if "collapse" in families:
        for f in files:
            measure_file_tool(b, "collapse", "exrdeepcollapse", f, COLLAPSE, emit, [],
                              "the input itself, flattened (the exact collapse changes nothing; noise 0)", False)
    if "defocus" in families:
        cam = ["--focal-length", "150", "--fstop", "1", "--focus-distance", "5"]  # CoC up to 4 px at 96x54
        run([b.tool("exrdeepdefocus"), render_file, "-o", os.path.join(work, "probe.exr"), "--force",
             "--quiet"] + cam, 0)
        measure_file_tool(b, "defocus", "exrdeepdefocus", render_file,
                          [(l, cam + args, m) for l, args, m in DEFOCUS], emit, cam,
                          "the scatter at quality 8, every subpixel (the tool's finest; docs/defocus.md "
                          "compares it with lens renders); noise 0", True)
    out.close()
    if not a.work:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
