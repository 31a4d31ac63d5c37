#!/usr/bin/env python3
"""bench/defocus_report.py on small raw input with two fog inputs (labels fog and fog_cuts): each
gets its own subsection with its title, a table holding only its rows, its figures and its own
"times the noise" sentence; the section opens with both ratios; the page outside the markers is
kept. A third input of bench_defocus --runs short (FOG_INPUTS of run_defocus.sh, its deeprender
flags in every row) gets a subsection titled by its flags, without the tolerance table and
figures."""
import json, os, subprocess, sys, tempfile

here = os.path.dirname(os.path.abspath(__file__))
script = os.path.join(here, "..", "..", "bench", "defocus_report.py")

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def timed(label, method, mean, band_mean, samples, **extra):
    r = {"label": label, "method": method, "mean": mean, "max": 0.005, "edge_mean": band_mean,
         "edge_max": 0.005, "all_mean": mean, "seconds": 1.5, "cpu_seconds": 2.5, "samples": samples,
         "threads": 2, "width": 10, "height": 5, "max_coc": 8.6, "band": 10, "coc_max_rel_diff": 1e-7,
         "coc_max_abs_diff": 1e-6, "input_samples": samples * 2, "band_pixels": 30, "band_kind": "fog",
         "mixed_mask_pairs": 0}
    r.update(extra)
    return r


rows = []
# fog: noise 2.5e-5 in the band, 3e-5 over the frame; the deep defocus 1e-4 and 1.2e-4 (4x, 4x).
# fog_cuts: the same truths; the deep defocus 5e-5 and 9e-5 (2x, 3x).
for label, band_mean, mean, samples in (("fog", 1e-4, 1.2e-4, 100), ("fog_cuts", 5e-5, 9e-5, 300)):
    rows += [timed(label, "pinhole", 2e-4, 2e-4, samples, seconds=0, cpu_seconds=0),
             timed(label, "truth-noise", 3e-5, 2.5e-5, 0, seconds=0, cpu_seconds=0),
             {"label": label, "method": "input-floor", "mean": 2e-5, "max": 0.004, "edge_mean": 2e-5,
              "edge_max": 0.003, "all_mean": 2e-5, "truth_scale": 2},
             timed(label, "deep-scatter", mean * 1.1, band_mean * 1.1, samples, quality=1),
             timed(label, "deep-scatter", mean, band_mean, samples, quality=8),
             timed(label, "deep-scatter-tolerance", mean, band_mean, samples, value_tolerance=0.02)]
# fog_nogrid: short runs only; the deep defocus 7.5e-5 in the band (3x).
short = {"render_flags": "--no-volume-grid"}
rows += [timed("fog_nogrid", "pinhole", 2e-4, 2e-4, 1000, seconds=0, cpu_seconds=0, **short),
         timed("fog_nogrid", "truth-noise", 3e-5, 2.5e-5, 0, seconds=0, cpu_seconds=0, **short),
         timed("fog_nogrid", "deep-scatter", 6e-5, 7.5e-5, 1000, quality=8, **short),
         timed("fog_nogrid", "deep-no-slices", 6e-4, 7.5e-4, 1000, quality=8, **short)]

with tempfile.TemporaryDirectory() as work:
    raw, page = os.path.join(work, "raw.jsonl"), os.path.join(work, "defocus.md")
    with open(raw, "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    with open(page, "w") as f:
        f.write("# Deep defocus\n\nbefore\n\n<!-- BEGIN FOG MEASUREMENTS -->\nold\n"
                "<!-- END FOG MEASUREMENTS -->\n\nafter\n")
    run = subprocess.run([sys.executable, script, raw, page, "cmd", os.path.join(work, "results")],
                         capture_output=True, text=True)
    check(run.returncode == 0, f"report failed: {run.stderr}")
    md = open(page).read()
    check("before" in md and "after" in md and "old" not in md, "the page outside the markers changed")
    parts = md.split("### ")
    check(len(parts) == 4, f"expected three fog subsections, got {len(parts) - 1}")
    if len(parts) == 4:
        fog, cuts, nogrid = parts[1], parts[2], parts[3]
        check(nogrid.startswith("Rendered with `deeprender --no-volume-grid`"), f"fog_nogrid title: {nogrid.splitlines()[0]}")
        check("2,000 input samples (`deeprender --no-volume-grid`)" in nogrid, "fog_nogrid: input samples")
        check("is 3.00 times the ground truth's own noise" in nogrid, "fog_nogrid: x noise sentence")
        check("value tolerance" not in nogrid and ".png" not in nogrid, "fog_nogrid: no tolerance table, no figures")
        check(len([l for l in nogrid.splitlines() if l.startswith("| deep scatter, volumes not sliced")]) == 1,
              "fog_nogrid: its unsliced row")
        check(fog.startswith("The default render"), f"fog title: {fog.splitlines()[0]}")
        check(cuts.startswith("Rendered with the media cut") and "--volume-depth-ratio 0.25" in cuts.splitlines()[0],
              f"fog_cuts title: {cuts.splitlines()[0]}")
        for name, text, band, frame, samples in (("fog", fog, "4.00", "4.00", "200"),
                                                 ("fog_cuts", cuts, "2.00", "3.00", "600")):
            check(f"is {band} times the ground truth's own noise (mean), over the frame {frame} times" in text,
                  f"{name}: x noise sentence")
            check(f"{samples} input samples" in text, f"{name}: input samples")
            q8 = [l for l in text.splitlines() if l.startswith("| deep scatter, quality 8 |")]
            check(len(q8) == 1, f"{name}: {len(q8)} quality 8 rows in its table")
            noise = [l for l in text.splitlines() if l.startswith("| ground truth vs itself")]
            check(len(noise) == 1, f"{name}: {len(noise)} noise rows in its table")
            check(f"(results/defocus-{name}.png)" in text and f"(results/defocus-{name}-edge.png)" in text,
                  f"{name}: figures")
        check("the default render 4.00x; rendered with the media cut at the depths 1.25^k 2.00x; rendered with "
              "`deeprender --no-volume-grid` 3.00x (target: 2x)" in md,
              "the opening comparison of both inputs")

if failures:
    print("\n".join("FAIL: " + f for f in failures))
    sys.exit(1)
print("defocus_report: ok")
