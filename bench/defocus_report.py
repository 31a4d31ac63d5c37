#!/usr/bin/env python3
"""Turns bench_defocus's JSON lines into the measurements section of docs/defocus.md (between
the BEGIN/END MEASUREMENTS markers; the rest of the page is left alone).
   defocus_report.py RESULTS.jsonl DEFOCUS.md COMMAND [FIGURES_DIR]
FIGURES_DIR is where bench_defocus --png-dir wrote the figures (default: beside DEFOCUS.md); the
page links them relative to its own folder."""
import datetime
import json
import os
import platform
import sys

BEGIN, END = "<!-- BEGIN MEASUREMENTS -->", "<!-- END MEASUREMENTS -->"

NAMES = {
    "input-floor": "input: pinhole deep render vs a 1024-sample pinhole render",
    "truth-noise": "ground truth vs itself with another seed (its noise)",
    "pinhole": "no defocus (the pinhole image)",
    "sliced-2d": "2D depth-sliced defocus of the flattened image",
    "sliced-2d-normalised": "2D depth-sliced, holes filled (normalised)",
    "deep-gather": "deep, gather preview",
    "deep-scatter": "deep scatter",
    "deep-no-stacks": "deep scatter, stacks not composited first",
}


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores"


def f(v):
    return "-" if v is None else ("0" if v == 0 else (f"{v:.2e}" if v < 0.001 else f"{v:.4f}"))


def name(r):
    n = NAMES.get(r["method"], r["method"])
    if r["method"] in ("deep-scatter", "deep-no-stacks") and "quality" in r:
        n += f", quality {r['quality']}"
    return n


def quality_table(rows):
    px = rows[0]["width"] * rows[0]["height"]
    out = ["| method | frame mean | frame max | edge mean | edge max | CPU s | wall s | samples a pixel |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    order = ["input-floor", "truth-noise", "pinhole", "sliced-2d", "sliced-2d-normalised", "deep-gather",
             "deep-scatter", "deep-no-stacks"]
    for m in order:
        for r in rows:
            if r["method"] != m:
                continue
            timed = m not in ("input-floor", "truth-noise", "pinhole")
            samples = f"{r['samples'] / px:.2f}" if r.get("samples") and m.startswith("deep") else "-"
            out.append(f"| {name(r)} | {f(r['mean'])} | {f(r['max'])} | {f(r['edge_mean'])} | {f(r['edge_max'])} "
                       f"| {r['cpu_seconds']:.2f} | {r['seconds']:.2f} | {samples} |" if timed else
                       f"| {name(r)} | {f(r['mean'])} | {f(r['max'])} | {f(r['edge_mean'])} | {f(r['edge_max'])} "
                       f"| - | - | - |")
    return "\n".join(out)


def tolerance_table(rows):
    px = rows[0]["width"] * rows[0]["height"]
    out = ["| value tolerance | samples a pixel | frame mean | edge mean | edge max | CPU s |",
           "|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if r["method"] == "deep-scatter-tolerance":
            out.append(f"| {r['value_tolerance']:g} | {r['samples'] / px:.2f} | {f(r['mean'])} | {f(r['edge_mean'])} "
                       f"| {f(r['edge_max'])} | {r['cpu_seconds']:.2f} |")
    return "\n".join(out)


def main():
    results, page, command = sys.argv[1], sys.argv[2], sys.argv[3]
    here = os.path.dirname(os.path.abspath(page))
    figures = os.path.relpath(os.path.abspath(sys.argv[4]), here) if len(sys.argv) > 4 else "."
    prefix = "" if figures == "." else figures.replace(os.sep, "/") + "/"
    rows = [json.loads(line) for line in open(results) if line.strip()]
    labels = []
    for r in rows:
        if r["label"] not in labels:
            labels.append(r["label"])
    titles = {"far": "Focus on the background (the foreground card and disk blurred)",
              "near": "Focus on the foreground (the background blurred)"}
    text = [BEGIN, "",
            f"Measured by `{command}` on {datetime.date.today()}, {machine()}, load average "
            f"{os.getloadavg()[0]:.1f}. Errors are absolute differences of R, G, B, A against the ground truth, "
            "each pixel the mean over the four channels (mean) or the largest one (max); *frame* is the image "
            "without a border band as wide as the largest circle of confusion (what lies beyond the border is not "
            "in the input), *edge* is the band of that width around the foreground's silhouette inside the frame. "
            "Times are for defocusing and flattening, on the number of threads given (CPU s is the process CPU "
            "time, steadier than wall time on a shared machine).", ""]
    for label in labels:
        lr = [r for r in rows if r["label"] == label]
        timed = [r for r in lr if "width" in r]
        t0 = timed[0]
        text += [f"### {titles.get(label, label)}", "",
                 f"{t0['width']} x {t0['height']} pixels, {t0['input_samples']:,} input samples, largest circle of "
                 f"confusion {t0['max_coc']:.2f} px (border and edge band {t0['band']} px), {t0['threads']} thread(s). "
                 f"The library's circle of confusion matches the renderer's `CameraModel::confusionRadiusPixels` at "
                 f"every input depth within {t0['coc_max_abs_diff']:.1e} px ({t0['coc_max_rel_diff']:.1e} relative "
                 f"where it is over 0.01 px; the renderer computes in float).", "",
                 quality_table(lr), "",
                 "Output samples against the value tolerance (quality 8; the default is 0.02):", "",
                 tolerance_table(timed), "",
                 f"![{label}]({prefix}defocus-{label}.png)", "",
                 f"Top: ground truth, deep defocus (quality 8), 2D depth-sliced with holes filled. Bottom: the "
                 f"pinhole input, |deep - truth| x 4, |2D - truth| x 4.", "",
                 f"![{label} edge]({prefix}defocus-{label}-edge.png)", "",
                 "Edge, 3x: ground truth, deep defocus, 2D depth-sliced with holes filled, 2D depth-sliced plain.", ""]
    text.append(END)
    body = open(page).read() if os.path.exists(page) else f"# Deep defocus\n\n{BEGIN}\n{END}\n"
    if BEGIN not in body:
        body += f"\n{BEGIN}\n{END}\n"
    a, b = body.index(BEGIN), body.index(END) + len(END)
    open(page, "w").write(body[:a] + "\n".join(text) + body[b:])
    print("\n".join(text))


if __name__ == "__main__":
    main()
