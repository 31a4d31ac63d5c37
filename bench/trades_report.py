#!/usr/bin/env python3
"""The trade report: docs/results/trades/*.png and docs/results/trades.md from the raw results
bench/trades_measure.py writes (one JSON object a line):
    trades_report.py RESULTS.jsonl OUT_DIR [--note TEXT]
OUT_DIR gets trades.md and trades/FAMILY.png. A row: family, scene, setting, cpu (CPU seconds of
the operation on one thread), wall (wall seconds on all cores), threads, error (mean against the
reference), error_max, reference (what the reference is), reference_noise (the reference against
itself with another seed, or 0 when it is exact), marks (["default", "draft", ...]), and
optionally extra (a short text for the table).
A point is dominated when another point of its family and scene is no slower and no worse, and
better in one of the two; the others form the Pareto front."""
import json, math, os, sys
from collections import OrderedDict

FAMILY_TITLES = OrderedDict([
    ("samples", "Renderer: camera samples a pixel"),
    ("ao", "Ambient occlusion: rays a shading point, or HBAO"),
    ("shadows", "Shadows: rays or maps"),
    ("volume", "Volumes: method and steps"),
    ("render-collapse", "Renderer: hit collapsing"),
    ("shading-rate", "Renderer: micropolygon shading rate (reyes mode) against ray mode"),
    ("collapse", "exrdeepcollapse: tolerances and the sample limit"),
    ("flatten", "exrdeepflatten: analytic or numeric"),
    ("defocus", "exrdeepdefocus: method and quality"),
    ("presets", "deeprender --quality: the presets against today's default"),
])
PRESETS = ("draft", "preview", "final")
# What a reader must know to read a family's figure (method, not results: those are in the tables).
FAMILY_NOTES = {
    "collapse": "A collapse is paid for in the tool's own time and bought back downstream: fewer samples "
                "(the notes column) to store, read, merge and flatten. On time alone the sample limit "
                "rarely earns its place; draft's K 4 is the smallest file, not the fastest collapse.",
    "flatten": "The files are small: most of each time is the process's start-up and the read, which "
               "every mode shares; numeric mode saves at most that little.",
    "defocus": "The reference is the tool's own finest setting, so quality 8 has error 0 by construction; "
               "against lens-rendered ground truth (docs/defocus.md) quality 2 is as close as 8, which "
               "is why preview uses it.",
    "ao": "HBAO at `--hbao-texels` 1 (pixel resolution, its default), 2 and 4 (`--hbao-half`): `hbao DxS Nt` "
          "is D directions, S steps, N texels a pixel side. The error is against the renderer's reference, "
          "the unattenuated ray-traced visibility users see, which HBAO does not estimate (it estimates an "
          "attenuated obscurance); docs/results/ao.md measures both quantities and the AO pass alone. Here "
          "the AO pass is a small part of each render's time.",
    "shading-rate": "`--mode reyes --shading-rate R` (micropolygon area in pixels; 1 the default, the star) "
                    "with the default specular filter (sample: the lights' specular at the camera samples), "
                    "three rates with `--specular-filter widen` (at the vertices, `--specular-aa` 1/6), and "
                    "ray mode at 64 samples (the renderer's default) beside them. The reference is the "
                    "ray-mode one every renderer family uses, so a reyes render's error also holds what "
                    "the two modes shade differently (AO, diffuse and shadows at vertices, interpolated), "
                    "not only the rate; docs/results/reyes-highlights.md measures the highlights' energy "
                    "against ray mode and a 16x supersampled reference. The default's error falls with the rate "
                    "(the samples shade the highlights as ray mode does); widen's largest error stays at the "
                    "chrome ball's highlight, which its vertices alias, at every rate. Ray mode at 64 "
                    "samples shares the reference's camera jitter (seed 0) and differs from it in the AO "
                    "rays alone, so its small error is not a fair mark for reyes, whose sampling differs: "
                    "read a reyes point against the dashed line, the ray render against itself at "
                    "another seed. At 96x54 the rate moves the time little (the micropolygons are a few "
                    "thousand; start-up, the hider's 64 samples a pixel and AO dominate): on everything.json "
                    "rates 4, 1 and 0.25 took within about 10% of one another in interleaved runs, ray "
                    "mode about 0.9x of them, so their order in time is within the load's noise; on "
                    "pbr_sweep.json rate 0.25 costs about 1.5x rate 4.",
    "presets": "Whole renders with each preset against the same reference, at a larger size than the "
               "knob families so that start-up weighs less.",
}


def pareto(points):
    """For each (time, error) the index of one point that dominates it, or None when it is on
    the front. A point dominates another when it is no slower and no worse and better in one."""
    out = []
    for i, (ti, ei) in enumerate(points):
        by = None
        for j, (tj, ej) in enumerate(points):
            if j != i and tj <= ti and ej <= ei and (tj < ti or ej < ei):
                by = j
                break
        out.append(by)
    return out


def load(path):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    groups = OrderedDict()
    for r in rows:
        groups.setdefault(r["family"], OrderedDict()).setdefault(r["scene"], []).append(r)
    return groups


def fmt(v, digits=3):
    if v is None:
        return "-"
    if v == 0:
        return "0"
    return f"{v:.{digits}g}" if abs(v) >= 1e-3 else f"{v:.{digits - 1}e}"


def plot_family(family, scenes, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(scenes)
    fig, axes = plt.subplots(1, n, figsize=(6.0 * n, 4.6), squeeze=False)
    for ax, (scene, rows) in zip(axes[0], scenes.items()):
        errors = [r["error"] for r in rows if r["error"] > 0]
        noise = max((r.get("reference_noise") or 0) for r in rows)
        floor = min(errors + ([noise] if noise > 0 else [])) / 4 if errors else 1e-6
        y = [max(r["error"], floor) for r in rows]
        x = [r["cpu"] for r in rows]
        dom = pareto([(r["cpu"], r["error"]) for r in rows])
        front = sorted((x[i], y[i]) for i in range(len(rows)) if dom[i] is None)
        if front:
            # The front as a staircase: what the best setting costing at most t achieves.
            fx, fy = [front[0][0]], [front[0][1]]
            for a, b in front[1:]:
                fx += [a, a]
                fy += [fy[-1], b]
            fx.append(max(x) * 1.5)
            fy.append(fy[-1])
            ax.plot(fx, fy, "-", color="C0", lw=1.2, alpha=0.7, label="Pareto front")
        for i, r in enumerate(rows):
            on = dom[i] is None
            ax.plot(x[i], y[i], "o" if on else "x", color="C0" if on else "0.55", ms=6 if on else 6,
                    mfc="C0" if on else "none")
            marks = r.get("marks", [])
            if "default" in marks:
                ax.plot(x[i], y[i], "*", ms=16, mfc="none", mec="C3", mew=1.5)
            for k, p in enumerate(PRESETS):
                if p in marks:
                    ax.plot(x[i], y[i], "s", ms=11 + 4 * k, mfc="none", mec=f"C{k + 1}", mew=1.2)
            label = r["setting"] + ("" if r["error"] > 0 else " (error 0)")
            ax.annotate(label, (x[i], y[i]), textcoords="offset points", xytext=(5, 4), fontsize=6.5,
                        color="0.1" if on else "0.5")
        if noise > 0:
            ax.axhline(noise, ls="--", color="0.4", lw=0.8)
            ax.annotate("reference noise", (min(x), noise), textcoords="offset points", xytext=(0, 3),
                        fontsize=6.5, color="0.4")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(min(x) / 1.6, max(x) * 2.2)
        ax.set_title(scene, fontsize=9)
        ax.set_xlabel("CPU seconds, one thread")
        ax.set_ylabel("mean |error| against the reference")
        ax.grid(True, which="both", alpha=0.25)
    # A legend of the markers, drawn once.
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="C0", marker="o", ls="-", label="on the front"),
               Line2D([], [], color="0.55", marker="x", ls="", label="dominated"),
               Line2D([], [], color="C3", marker="*", ls="", mfc="none", ms=12, label="today's default")]
    handles += [Line2D([], [], color=f"C{k + 1}", marker="s", ls="", mfc="none", ms=9, label=p)
                for k, p in enumerate(PRESETS)]
    axes[0][0].legend(handles=handles, fontsize=7, loc="best")
    fig.suptitle(FAMILY_TITLES.get(family, family), fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def table(rows):
    dom = pareto([(r["cpu"], r["error"]) for r in rows])
    threads = max(r.get("threads", 0) for r in rows)
    md = [f"| setting | CPU s, 1 thread | wall s, {threads} threads | mean error | max error | front | marks | notes |",
          "|---|---:|---:|---:|---:|---|---|---|"]
    for i, r in enumerate(rows):
        where = "front" if dom[i] is None else f"dominated by {rows[dom[i]]['setting']}"
        md.append(f"| {r['setting']} | {fmt(r['cpu'])} | {fmt(r.get('wall'))} | {fmt(r['error'])} | "
                  f"{fmt(r.get('error_max'))} | {where} | {', '.join(r.get('marks', []))} | {r.get('extra', '')} |")
    return md


def preset_ratios(rows):
    """How much faster and how much worse each preset is than final, and final against the default."""
    by = {m: r for r in rows for m in r.get("marks", [])}
    if "final" not in by:
        return []
    f = by["final"]
    out = []
    for p in ("draft", "preview"):
        if p in by:
            r = by[p]
            out.append(f"{p}: {f['cpu'] / r['cpu']:.1f}x faster than final in CPU "
                       f"({fmt(r['cpu'])} against {fmt(f['cpu'])} s), mean error {fmt(r['error'])} against {fmt(f['error'])}.")
    if "default" in by:
        d = by["default"]
        out.append(f"final against today's default: CPU {fmt(f['cpu'])} and {fmt(d['cpu'])} s, mean error "
                   f"{fmt(f['error'])} and {fmt(d['error'])} (the same options: final is never worse).")
    return [" ".join(out), ""] if out else []


def main(argv):
    if len(argv) < 3:
        sys.exit("usage: trades_report.py RESULTS.jsonl OUT_DIR [--note TEXT]")
    results, out = argv[1], argv[2]
    note = argv[argv.index("--note") + 1] if "--note" in argv else ""
    groups = load(results)
    os.makedirs(os.path.join(out, "trades"), exist_ok=True)
    md = ["# Speed against accuracy, every knob on one clock", "",
          "Written by `bench/trades_report.py` from the raw results of `bench/trades_measure.py`",
          "(`bench/run_all.sh` runs both). " + note, "",
          "Time is the CPU seconds (user + system) of the tool's process run with `--threads 1`: the",
          "operation with its file read and write, which every setting of a scene shares. Wall seconds",
          "on all cores are beside it. Error is the mean absolute difference of the flattened RGBA",
          "(analytic flatten, box filter) over every pixel and channel against the reference each",
          "section names. Every render runs with seed 0, the reference's, so the camera jitter is shared",
          "and an error measures what the setting changes; the reference's own noise, the dashed line, is",
          "the reference against itself with another seed: what a different jitter alone changes, larger",
          "than most of those errors at these small sizes. A point is dominated (grey x) when",
          "another setting of the same scene is no slower and no worse; the others are the Pareto front",
          "(the line: the least error for at most that time). The red star is today's default, the",
          "squares the `--quality` presets (draft, preview, final).", ""]
    order = [f for f in FAMILY_TITLES if f in groups] + [f for f in groups if f not in FAMILY_TITLES]
    for family in order:
        scenes = groups[family]
        png = os.path.join("trades", f"{family}.png")
        plot_family(family, scenes, os.path.join(out, png))
        md += [f"## {FAMILY_TITLES.get(family, family)}", "", f"![{family}]({png})", ""]
        if family in FAMILY_NOTES:
            md += [FAMILY_NOTES[family], ""]
        for scene, rows in scenes.items():
            ref = rows[0].get("reference", "")
            noise = max((r.get("reference_noise") or 0) for r in rows)
            startup = rows[0].get("startup_cpu")
            md += [f"**{scene}**. Reference: {ref}; its noise {fmt(noise)}."
                   + (f" Start-up (a 1x1 render: libraries, scene, textures), part of every time: "
                      f"{fmt(startup)} s." if startup else "")
                   + (f" Binaries of {', '.join(sorted({r['commit'] for r in rows if r.get('commit')}))}."
                      if any(r.get("commit") for r in rows) else ""), ""]
            md += table(rows) + [""]
            if family == "presets":
                md += preset_ratios(rows)
    open(os.path.join(out, "trades.md"), "w").write("\n".join(md) + "\n")


if __name__ == "__main__":
    main(sys.argv)
