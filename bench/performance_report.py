#!/usr/bin/env python3
"""docs/results/performance.md from bench/run_all.sh's results:
performance_report.py RESULTS DOCS SECONDS FULL [PAGES]
DOCS is the docs folder: the report and its plots go to DOCS/results beside the other generated
pages; the guides are in DOCS. PAGES holds the pages this run's scripts wrote (quick runs write
them beside the results, so the full-run pages stay); tables and trades are taken from there,
else from where the pages are kept."""
import json, os, platform, re, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

results, docs, seconds, full = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
out = os.path.join(docs, "results")
pages = sys.argv[5] if len(sys.argv) > 5 else out
GUIDES = {"collapse.md", "defocus.md", "volumes.md"}  # in DOCS; every other page is in DOCS/results

def kept_path(page):
    return os.path.join(docs if page in GUIDES else out, page)

def page_path(page):
    """This run's version of a page if it wrote one, else the kept one."""
    mine = os.path.join(pages, page)
    return mine if os.path.exists(mine) else kept_path(page)

def link(page):
    """A Markdown link to the kept page, from the report's folder."""
    return f"[{page}]({os.path.relpath(kept_path(page), out)})"
scaling = [json.loads(l) for l in open(os.path.join(results, "scaling.jsonl"))]
memory = [json.loads(l) for l in open(os.path.join(results, "memory.jsonl"))]
cores = os.cpu_count()

# --- scaling plots
fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
for ax, axis, xkey, title in [(axes[0], "spp", "spp", "samples per pixel (64x64, disjoint depths)"),
                              (axes[1], "spp_overlapping", "spp", "samples per pixel (64x64, all overlapping)"),
                              (axes[2], "size", "width", "image side (8 samples a pixel)")]:
    for op, colour in [("flatten", "C0"), ("merge", "C1"), ("write", "C2"), ("read", "C3")]:
        for threads, style in [(1, "-"), (cores, "--")]:
            pts = sorted((r[xkey], r[op]) for r in scaling if r["axis"] == axis and r["threads"] == threads)
            if pts:
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, color=colour, marker="o", ms=3,
                          label=f"{op}, {threads} thread{'s' if threads > 1 else ''}")
    ax.set_xlabel(title)
    ax.set_ylabel("seconds")
    ax.grid(True, which="both", alpha=0.3)
axes[0].legend(fontsize=7)
fig.tight_layout()
os.makedirs(out, exist_ok=True)
fig.savefig(os.path.join(out, "performance-scaling.png"), dpi=110)

def slope(axis, op, threads, xkey):
    pts = sorted((r[xkey] * (r["height"] if xkey == "width" else 1), r[op]) for r in scaling
                 if r["axis"] == axis and r["threads"] == threads and r[op] > 0)
    if len(pts) < 2:
        return float("nan")
    import math
    (x0, y0), (x1, y1) = pts[len(pts) // 2 - 1] if len(pts) > 3 else pts[0], pts[-1]
    return math.log(y1 / y0) / math.log(x1 / x0)

def tables(path, captions=None):
    """The Markdown tables of a page as rows of cells; with `captions`, also appends each table's
    caption (the last line of text before it) to that list."""
    out, cur, last = [], [], ""
    for line in open(path):
        if line.startswith("|"):
            if not cur and captions is not None:
                captions.append(last)
            cur.append([c.strip() for c in line.strip().strip("|").split("|")])
        else:
            if cur:
                out.append(cur)
                cur = []
            if line.strip():
                last = line.strip()
    if cur:
        out.append(cur)
    return out

def headline(page, pattern):
    path = page_path(page)
    if not os.path.exists(path):
        return "(page missing)"
    for line in open(path):
        if re.search(pattern, line):
            return line.strip()
    return "(see the page)"

load = open("/proc/loadavg").read().split()[0]
md = ["# Performance", "",
      f"Written by `bench/run_all.sh{' --full' if full else ''}` in {seconds} s on {cores} cores ({platform.machine()}), "
      f"load average {load} at the end. {'Full' if full else 'Quick'} settings: "
      + ("the individual scripts' own repetitions." if full else "one repetition each, smaller inputs; `--full` for the individual scripts' settings."),
      "Ratios are measured side by side in one run; absolute times on shared machines are noisy.", "",
      "## Against the peers", ""]
for page, title, peers in [
        ("performance-io.md", "Read and write", "OpenEXR's DeepScanLineInputFile loop, OpenImageIO, pure decode"),
        ("performance-flatten.md", "Flatten", "OpenImageIO's deep flatten, OpenEXR's flattening reader"),
        ("performance-compositing.md", "Merge and holdout", "`oiiotool --deepmerge`, `--deepholdout`, whole tools alternated"),
        ("performance-render.md", "Renderer", "Embree's nearest-hit throughput on the same rays")]:
    md += [f"### {title}", "", f"Against {peers}; this run's table (details: {link(page)}):", ""]
    path = page_path(page)
    captions = []
    found = tables(path, captions) if os.path.exists(path) else []
    if found:
        if captions[0] and not captions[0].startswith("#"):
            md += [captions[0], ""]
        md += ["| " + " | ".join(row) + " |" for row in found[0]]
    else:
        md.append("(no table: the page is missing)")
    md.append("")
md += [
      "## Scaling with the work", "", "![scaling](performance-scaling.png)", "",
      "Solid: one thread; dashed: all cores. Slopes on log-log axes (1 = linear), one thread:", "",
      "| input | flatten | merge | write | read |", "|---|---|---|---|---|"]
for axis, xkey, name in [("spp", "spp", "samples per pixel, disjoint depths"),
                         ("spp_overlapping", "spp", "samples per pixel, all overlapping"),
                         ("size", "width", "pixels (image size)")]:
    md.append(f"| {name} | " + " | ".join(f"{slope(axis, op, 1, xkey):.2f}" for op in ["flatten", "merge", "write", "read"]) + " |")
work = slope("spp_overlapping", "group_samples", 1, "spp") if all("group_samples" in r for r in scaling) else float("nan")
md += ["", "Disjoint samples (what a collapsed render holds) cost time linear in their number. Samples that",
       "all overlap each other in depth cost more than linear in flatten, though no longer in the compositing",
       "of one subpixel: volumes there are one sweep, O(n log n) ([flatten.md](../flatten.md)). The work grows",
       "itself: with partial and scattered masks a pixel splits into more subpixel groups, each holding more",
       f"of its samples (their sum over the groups, `group_samples`, grows with slope {work:.2f} here), and the",
       "70% hard surfaces of this input cost O(m^2) an interval in m overlapping ones. Merge is linear: each",
       "input's pixels are merged in order, not sorted. A tidy image (`exrdeepmerge --tidy`) or a collapse",
       "removes the overlap before flattening.", "",
       "## Peak memory against the decoded size", "",
       "| file | samples | decoded MB | libdeep peak / decoded | OpenEXR loop | OpenImageIO |", "|---|---|---|---|---|---|"]
byfile = {}
for m in memory:
    byfile.setdefault(m["file"], {})[m["reader"]] = m
for f, r in sorted(byfile.items(), key=lambda kv: kv[1]["libdeep"]["samples"]):
    dec = r["libdeep"]["decoded_bytes"]
    ratio = lambda k: f"{(r[k]['peak_kib'] - r[k]['rss_before_kib']) * 1024 / dec:.2f}" if k in r and dec else "-"
    md.append(f"| {os.path.basename(f)} | {r['libdeep']['samples']} | {dec / 1e6:.1f} | {ratio('libdeep')} | {ratio('openexr')} | {ratio('oiio')} |")
md += ["", "Peak is the growth of the resident set during one read, over the decoded size of the samples.", "",
       "## Every speed/accuracy trade", ""]
# The trade report (bench/trades_measure.py, trades_report.py): every knob on one clock.
trades_page = kept_path("trades.md")  # written in place by quick runs too
if os.path.exists(trades_page):
    figures = [l.strip() for l in open(trades_page) if l.startswith("![")]
    md += [f"Error against CPU seconds on one thread for every knob, each point labelled with its setting,",
           f"the Pareto front drawn, the default and the `--quality` presets marked; tables and references",
           f"in {link('trades.md')}.", ""]
    md += [f + "\n" for f in figures]
md += ["", f"The pages the knobs come from: flatten steps ({link('performance-flatten.md')}), the collapse limit",
       f"and tolerances ({link('collapse.md')}), HBAO settings ({link('ao.md')}), shadow maps",
       f"({link('shadows.md')}), indirect light ({link('indirect.md')}), volume methods "
       f"({link('volumes.md')}), defocus quality",
       f"({link('defocus.md')}).", ""]
open(os.path.join(out, "performance.md"), "w").write("\n".join(md) + "\n")
