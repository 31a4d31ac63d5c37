#!/usr/bin/env python3
"""What each "skip the work the scene does not use" saves: docs/results/skips.md.
    skips_measure.py BIN_DIR OUT.md [--resolution WxH] [--before BIN_DIR] [--reps N] [--note TEXT]
Renders variants of samples/scenes/everything.json (written to a temporary folder) with
--threads 1 and takes the CPU seconds (user + system) of the process, the least of --reps runs.
With --before, each scene a skip applies to runs with both binaries alternately, --reps times, and
the saving is the median of the paired ratios 1 - now / before, its range beside it: runs side by
side see the same load, so the pairs resolve savings smaller than the spread of repeated figures.
A skip is shown as the scene without the feature, the feature present but doing nothing (the work
a renderer without the skip would do, when a scene can express it), and the feature at work.
--before: the binaries of a commit without the skips added here, run on the same scenes."""
import argparse, copy, json, os, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENE = os.path.join(ROOT, "samples", "scenes", "everything.json")


def cpu_once(argv):
    before = os.times()
    subprocess.run(argv + ["--threads", "1", "--force", "--quiet"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = os.times()
    return (after.children_user - before.children_user) + (after.children_system - before.children_system)


def cpu_of(argv, reps):
    return min(cpu_once(argv) for _ in range(reps))


def paired(argv_now, argv_before, reps):
    """Both argv alternately, reps times: (least now, least before, the ratios now / before)."""
    now, before = [], []
    for _ in range(reps):
        now.append(cpu_once(argv_now))
        before.append(cpu_once(argv_before))
    return min(now), min(before), [n / b for n, b in zip(now, before)]


def variants():
    base = json.load(open(SCENE))
    textures = os.path.join(ROOT, "samples", "textures")

    def absolute(scene):
        text = json.dumps(scene).replace("../textures/", textures + "/")
        return json.loads(text)

    def edit(f):
        s = copy.deepcopy(base)
        f(s)
        return absolute(s)

    def zero_fog(s):
        for m in s["media"]:
            m["scattering"], m["absorption"] = 0, 0

    def no_env(s):
        s.pop("environment")

    def dark_light(s):
        for l in s["lights"]:
            l["intensity"] = 0

    def wall_matte(s):
        for o in s["objects"]:
            if o["name"] in ("wall", "floor"):
                o["matte"] = True

    def no_matte(s):
        for o in s["objects"]:
            o.pop("matte", None)

    no_media = lambda s: s.pop("media")
    return {
        "as is": absolute(base),
        "no media": edit(no_media),
        "fog of zero density": edit(zero_fog),
        "spot of intensity 0": edit(dark_light),
        "no lights": edit(lambda s: s.pop("lights")),
        "no environment": edit(no_env),
        "no environment, no AO": edit(lambda s: (no_env(s), s.pop("ambient_occlusion"))),
        "no media, no environment": edit(lambda s: (no_media(s), no_env(s))),
        "no media, no environment, no AO": edit(lambda s: (no_media(s), no_env(s), s.pop("ambient_occlusion"))),
        "no matte": edit(no_matte),
        "wall and floor matte": edit(wall_matte),
        "no media, no matte": edit(lambda s: (no_media(s), no_matte(s))),
        "no media, wall and floor matte": edit(lambda s: (no_media(s), wall_matte(s))),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin")
    ap.add_argument("out")
    ap.add_argument("--resolution", default="96x54")
    ap.add_argument("--before")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--note", default="", help="a sentence for the header: which commits the binaries are")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="skips_")
    paths = {}
    for name, scene in variants().items():
        paths[name] = os.path.join(work, name.replace(" ", "_").replace(",", "") + ".json")
        json.dump(scene, open(paths[name], "w"))

    def argv(name, bin_dir=None):
        return [os.path.join(bin_dir or a.bin, "deeprender"), paths[name], "--resolution", a.resolution,
                "-o", os.path.join(work, "out.exr")]

    def render(name, bin_dir=None):
        t = cpu_of(argv(name, bin_dir), a.reps)
        print(f"{name:32s} {'before' if bin_dir else 'now':6s} {t:.3f} s", flush=True)
        seen.setdefault((name, bin_dir), []).append(t)
        return t

    def render_pair(name):
        tn, tb, ratios = paired(argv(name), argv(name, a.before), a.reps)
        print(f"{name:32s} now {tn:.3f} s before {tb:.3f} s ratios {' '.join(f'{r:.3f}' for r in ratios)}",
              flush=True)
        seen.setdefault((name, None), []).append(tn)
        return tn, tb, sorted(ratios)

    seen = {}  # every figure of a scene and binary, for the spread of repeated measurements

    startup = cpu_of([os.path.join(a.bin, "deeprender"), paths["as is"], "--resolution", "1x1", "--samples", "1",
                      "-o", os.path.join(work, "s.exr")], a.reps)
    rows = []

    def row(skip, scene, floor, working, new=True):
        """scene: where the skip applies; floor: the scene without the feature; working: with it at work."""
        if a.before and new:
            tn, tb, ratios = render_pair(scene)
        else:
            tn, tb, ratios = render(scene), None, None
        rows.append((skip, scene, tn, tb, ratios, floor, render(floor), working,
                     render(working) if working else None, new))

    row("media of zero density: no volume work", "fog of zero density", "no media", "as is")
    row("a light that sends nothing: no shadow ray", "spot of intensity 0", "no lights", "as is", new=False)
    row("AO where it multiplies nothing (lights, no environment, no ao AOV): no AO rays",
        "no environment", "no environment, no AO", None)
    row("the same, without the fog", "no media, no environment", "no media, no environment, no AO", None)
    row("a matte's lighting (premultiplied by 0): not computed", "wall and floor matte", "no matte", None)
    row("the same, without the fog", "no media, wall and floor matte", "no media, no matte", None)
    row("the scene's own small holdout sphere", "as is", "no matte", None)

    fmt = lambda t: "-" if t is None else f"{t:.2f}"
    md = ["# What skipping unused work saves", "",
          f"Written by `bench/skips_measure.py` ({time.strftime('%Y-%m-%d', time.gmtime())}, "
          f"load average {open('/proc/loadavg').read().split()[0]}): samples/scenes/everything.json at {a.resolution} "
          f"(64 samples a pixel, the defaults) and variants of it the script makes, CPU seconds of the "
          f"deeprender process on one thread, the least of {a.reps} runs (where a commit before is "
          f"given, its binary and today's alternately, {a.reps} pairs). A 1x1 render (start-up: "
          f"libraries, scene, textures) takes {startup:.2f} s of every figure." + (f" {a.note}" if a.note else ""), "",
          "Each row: the scene the skip applies to, its time now and (for the skips added with this page,",
          "marked new) with the binaries of the commit before them (`--before`; the outputs are the same",
          "bit for bit, `scripts/output-digests.sh`), beside the scene without the feature (the least the",
          "skip can reach) and, where it differs, with the feature at work. Saved: the median over the",
          "pairs of 1 - now / before, the range over the pairs in brackets.", "",
          "| skip | new | scene | now, s | before, s | saved | without the feature | s | feature at work | s |",
          "|---|---|---|---:|---:|---:|---|---:|---|---:|"]
    for skip, scene, tn, tb, ratios, floor, tf, working, tw, new in rows:
        if ratios:
            saved = (f"{1 - ratios[len(ratios) // 2]:.1%} ({1 - ratios[-1]:.1%} to {1 - ratios[0]:.1%})"
                     if len(ratios) % 2 else f"{1 - (ratios[len(ratios) // 2 - 1] + ratios[len(ratios) // 2]) / 2:.1%} "
                     f"({1 - ratios[-1]:.1%} to {1 - ratios[0]:.1%})")
        else:
            saved = "-"
        md.append(f"| {skip} | {'yes' if new else ''} | {scene} | {fmt(tn)} | {fmt(tb)} | {saved} | {floor} | {fmt(tf)} | "
                  f"{working or '-'} | {fmt(tw)} |")
    spread = max(((max(v) - min(v)) / min(v) for v in seen.values() if len(v) > 1), default=None)
    if spread is not None:
        md += ["", f"The same scene measured again in this run (the least of {a.reps} runs each time) differed by up "
               f"to {spread:.0%}; a saving is resolved where its paired range stays above zero."]
    md += ["", "The skips that were there already, read from the code:", "",
           "| what the scene or file lacks | the work left out | where |", "|---|---|---|",
           "| media | volume integrator, per-ray segments, the volume grid | renderer/src/frame.cpp |",
           "| lights with shadows (or shadow maps chosen) | the ray tracer in micropolygon mode | shadingNeedsTracer, shading.cpp |",
           "| lights | shadow maps | frame.cpp |",
           "| a light's zero radiance at a point (outside a spot's cone, intensity 0, back-facing) | its shadow ray | LightSet::sample, Shader::shade |",
           "| AO in the scene, or `--ao off` | AO rays, the HBAO pre-pass | shading.cpp, frame.cpp |",
           "| the exact collapse (no depth tolerance) | the media's depth grid | frame.cpp |",
           "| partial masks in a pixel | subpixel groups: a pixel whose samples all cover every subpixel is one group, composited once | libdeep/src/flatten.cpp; docs/results/performance-flatten.md: full masks flatten faster than legacy files |",
           "| overlap in depth within a pixel's group | the interval sweep: disjoint samples composite whole with plain over | isDisjoint, compositeDisjoint (libdeep/src/composite_kernel.h) |", ""]
    open(a.out, "w").write("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
