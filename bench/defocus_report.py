#!/usr/bin/env python3
"""Turns bench_defocus's JSON lines into the measurements sections of docs/defocus.md: surfaces
between the BEGIN/END MEASUREMENTS markers, fog (rows measured with --band fog) between the
BEGIN/END FOG MEASUREMENTS markers; a section without rows and the rest of the page are left alone.
   defocus_report.py RESULTS.jsonl DEFOCUS.md COMMAND [FIGURES_DIR]
FIGURES_DIR is where bench_defocus --png-dir wrote the figures (default: beside DEFOCUS.md); the
page links them relative to its own folder."""
import datetime
import json
import os
import platform
import sys

BEGIN, END = "<!-- BEGIN MEASUREMENTS -->", "<!-- END MEASUREMENTS -->"
FOG_BEGIN, FOG_END = "<!-- BEGIN FOG MEASUREMENTS -->", "<!-- END FOG MEASUREMENTS -->"

NAMES = {
    "input-floor": "input: pinhole deep render vs a 1024-sample pinhole render",
    "truth-noise": "ground truth vs itself with another seed (its noise)",
    "pinhole": "no defocus (the pinhole image)",
    "sliced-2d": "2D depth-sliced defocus of the flattened image",
    "sliced-2d-normalised": "2D depth-sliced, holes filled (normalised)",
    "deep-gather": "deep, gather preview",
    "deep-scatter": "deep scatter",
    "deep-no-stacks": "deep scatter, stacks not composited first",
    "deep-no-slices": "deep scatter, volumes not sliced (`--volume-slice 0`)",
    "deep-slice-ratio": "deep scatter, volume slices of 0.5 px or a fraction {} of the CoC (`--volume-slice-ratio {}`)",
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
    if r["method"] == "input-floor" and r.get("truth_scale") == 2:
        n = "input: pinhole deep render vs a 256-sample pinhole render"
    if r["method"] == "deep-slice-ratio":
        n = n.format(f"{r['slice_ratio']:g}", f"{r['slice_ratio']:g}")
    if r["method"] in ("deep-scatter", "deep-no-stacks", "deep-no-slices", "deep-slice-ratio") and "quality" in r:
        n += f", quality {r['quality']}"
    return n


def quality_table(rows, region="edge"):
    px = rows[0]["width"] * rows[0]["height"]
    out = [f"| method | frame mean | frame max | {region} mean | {region} max | CPU s | wall s | samples a pixel |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    order = ["input-floor", "truth-noise", "pinhole", "sliced-2d", "sliced-2d-normalised", "deep-gather",
             "deep-scatter", "deep-no-stacks", "deep-slice-ratio", "deep-no-slices"]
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


def tolerance_table(rows, region="edge"):
    px = rows[0]["width"] * rows[0]["height"]
    out = [f"| value tolerance | samples a pixel | frame mean | {region} mean | {region} max | CPU s |",
           "|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if r["method"] == "deep-scatter-tolerance":
            out.append(f"| {r['value_tolerance']:g} | {r['samples'] / px:.2f} | {f(r['mean'])} | {f(r['edge_mean'])} "
                       f"| {f(r['edge_max'])} | {r['cpu_seconds']:.2f} |")
    return "\n".join(out)


def replace_section(body, begin, end, text):
    if begin not in body:
        body += f"\n{begin}\n{end}\n"
    a, b = body.index(begin), body.index(end) + len(end)
    return body[:a] + "\n".join(text) + body[b:]


def header(command):
    return (f"Measured by `{command}` on {datetime.date.today()}, {machine()}, load average "
            f"{os.getloadavg()[0]:.1f}. Errors are absolute differences of R, G, B, A against the ground truth, "
            "each pixel the mean over the four channels (mean) or the largest one (max); *frame* is the image "
            "without a border band as wide as the largest circle of confusion (what lies beyond the border is not "
            "in the input), ")


def surface_section(rows, command, prefix):
    labels = []
    for r in rows:
        if r["label"] not in labels:
            labels.append(r["label"])
    titles = {"far": "Focus on the background (the foreground card and disk blurred)",
              "near": "Focus on the foreground (the background blurred)"}
    text = [BEGIN, "",
            header(command) + "*edge* is the band of that width around the foreground's silhouette inside the frame. "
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
    return text


FOG_TITLES = {"fog": "The default render",
              "fog_cuts": "Rendered with the media cut at the depths 1.25^k (`deeprender --volume-depth-ratio 0.25`)"}


def fog_title(label, rows):
    """The subsection's title: a known label's, else the deeprender flags of its input."""
    flags = next((r.get("render_flags", "") for r in rows if "width" in r), "")
    return FOG_TITLES.get(label, f"Rendered with `deeprender {flags}`" if flags else label)


def noise_ratio(rows):
    """The deep defocus's (quality 8) mean error over the ground truth's own noise: (band, frame)."""
    noise = next((r for r in rows if r["method"] == "truth-noise"), None)
    best = next((r for r in rows if r["method"] == "deep-scatter" and r.get("quality") == 8), None)
    if not noise or not best or noise["edge_mean"] <= 0 or noise["mean"] <= 0:
        return None
    return best["edge_mean"] / noise["edge_mean"], best["mean"] / noise["mean"]


def fog_label_section(label, rows, prefix):
    timed = [r for r in rows if "width" in r]
    t0 = timed[0]
    ratios = noise_ratio(rows)
    ratio = "" if ratios is None else (
        f" In the fog band the deep defocus (quality 8) is {ratios[0]:.2f} times the ground truth's own noise "
        f"(mean), over the frame {ratios[1]:.2f} times.")
    flags = t0.get("render_flags", "")
    rendered = f"`deeprender {flags}`" if flags else "the renderer's volume depth grid"
    short = not any(r["method"] == "deep-scatter-tolerance" for r in rows)
    text = [f"### {fog_title(label, rows)}", "",
            f"{t0['width']} x {t0['height']} pixels, {t0['input_samples']:,} input samples ({rendered}), "
            f"largest circle of confusion {t0['max_coc']:.2f} px (border band {t0['band']} px), "
            f"{t0['threads']} thread(s); fog band {t0['band_pixels']:,} of {t0['width'] * t0['height']:,} pixels. "
            f"Pairs of volume samples of one pixel overlapping in depth with overlapping but different masks: "
            f"{t0.get('mixed_mask_pairs', 0):,}.{ratio}", "",
            quality_table(rows, "fog band"), ""]
    if short:  # bench_defocus --runs short: no tolerance rows, no figures
        return text
    return text + [
            "Output samples against the value tolerance (quality 8; the default is 0.02):", "",
            tolerance_table(timed, "fog band"), "",
            f"![{label}]({prefix}defocus-{label}.png)", "",
            "Top: ground truth, deep defocus (quality 8), 2D depth-sliced with holes filled. Bottom: the pinhole "
            "input, |deep - truth| x 4, |2D - truth| x 4.", "",
            f"![{label} crop]({prefix}defocus-{label}-edge.png)", "",
            "The near shaft in front of the post, 3x: ground truth, deep defocus, 2D depth-sliced with holes filled, "
            "2D depth-sliced plain.", ""]


def fog_section(rows, command, prefix):
    labels = []
    for r in rows:
        if r["label"] not in labels:
            labels.append(r["label"])
    text = [FOG_BEGIN, "",
            header(command) + "the *fog band* is the frame's pixels where the input's volume samples give at least "
            "half the flattened luminance. Times are for defocusing and flattening (CPU s is the process CPU time). "
            "Ground truth: the thin-lens render at 2x, box-averaged (256 lens samples a pixel), the same for every "
            "input.", ""]
    ratios = [(label, noise_ratio([r for r in rows if r["label"] == label])) for label in labels]
    if len(labels) > 1 and all(q is not None for _, q in ratios):
        text += ["Fog band, deep defocus (quality 8) against the ground truth's noise: " +
                 "; ".join(f"{fog_title(label, [r for r in rows if r['label'] == label]).split(' (')[0].lower()} "
                           f"{q[0]:.2f}x" for label, q in ratios) +
                 " (target: 2x).", ""]
    for label in labels:
        text += fog_label_section(label, [r for r in rows if r["label"] == label], prefix)
    text.append(FOG_END)
    return text


def main():
    results, page, command = sys.argv[1], sys.argv[2], sys.argv[3]
    here = os.path.dirname(os.path.abspath(page))
    figures = os.path.relpath(os.path.abspath(sys.argv[4]), here) if len(sys.argv) > 4 else "."
    prefix = "" if figures == "." else figures.replace(os.sep, "/") + "/"
    rows = [json.loads(line) for line in open(results) if line.strip()]
    fog_labels = {r["label"] for r in rows if r.get("band_kind") == "fog"}
    surface = [r for r in rows if r["label"] not in fog_labels]
    fog = [r for r in rows if r["label"] in fog_labels]
    body = open(page).read() if os.path.exists(page) else "# Deep defocus\n"
    if surface:
        text = surface_section(surface, command, prefix)
        body = replace_section(body, BEGIN, END, text)
        print("\n".join(text))
    if fog:
        text = fog_section(fog, command, prefix)
        body = replace_section(body, FOG_BEGIN, FOG_END, text)
        print("\n".join(text))
    open(page, "w").write(body)


if __name__ == "__main__":
    main()
