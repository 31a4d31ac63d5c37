#!/usr/bin/env python3
"""Plot of bench_volume's CSV (error against time per method) and the speed ratios at equal error.

Usage: volume_report.py RESULTS.csv OUT.png
Prints, for each hybrid and analytic row, the time ray marching needs for the same error
(log-log interpolation between the marching rows; extrapolated beyond the finest one, and said so).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
references = [r for r in rows if r["method"] == "references"]
rows = [r for r in rows if r["method"] != "references"]
between = float(references[0]["mae"]) if references else None
for r in rows:
    for k in ("ms", "mae", "rmse", "max", "mae_analytic", "shadow_rays", "evaluations", "segments"):
        r[k] = float(r[k])
    r["steps"] = int(r["steps"])
    r["order"] = int(r["order"])
march = sorted((r for r in rows if r["method"] == "march"), key=lambda r: r["steps"])


def march_time_at(err, key):
    """Marching time for error `err` (log-log between neighbours), and whether extrapolated."""
    pts = [(math.log(r[key]), math.log(r["ms"])) for r in march if r[key] > 0]
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e1 <= math.log(err) <= e0:
            f = (math.log(err) - e0) / (e1 - e0)
            return math.exp(t0 + f * (t1 - t0)), False
    (e0, t0), (e1, t1) = pts[-2], pts[-1]
    if math.log(err) > pts[0][0]:
        (e0, t0), (e1, t1) = pts[0], pts[1]
    f = (math.log(err) - e0) / (e1 - e0)
    return math.exp(t0 + f * (t1 - t0)), True


print("| method | time (ms) | rel. MAE (vs marching ref.) | marching at that error (ms) | speed-up "
      "| rel. MAE (vs analytic ref.) | marching at that error (ms) | speed-up |")
print("|---|---|---|---|---|---|---|---|")
for r in rows:
    if r["method"] == "march":
        continue
    cells = [r["name"], f"{r['ms']:.1f}"]
    for key in ("mae", "mae_analytic"):
        finest = min(m[key] for m in march)
        t, extra = march_time_at(r[key], key)
        if key == "mae" and between and r[key] <= 1.2 * between:
            cells += [f"{r[key]:.2e}", "at the marching reference's own error", "-"]
        elif r[key] < finest / 2:  # far beyond the finest marching: no honest extrapolation
            cells += [f"{r[key]:.2e}", "beyond the range measured", "-"]
        else:
            cells += [f"{r[key]:.2e}", f"{t:.0f}{' (extrapolated)' if extra else ''}",
                      f"{t / r['ms']:.1f}x"]
    print("| " + " | ".join(cells) + " |")

fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
for ax, key, title in ((axes[0], "mae", "against ray marching, 20000 steps"),
                       (axes[1], "mae_analytic", "against analytic, Gauss-Legendre 32")):
    for method, style, label in (("march", "o-", "ray marching (N steps)"),
                                 ("hybrid", "s-", "hybrid (N steps inside the shadow span)"),
                                 ("analytic", "^-", "analytic (Gauss-Legendre order)")):
        pts = [r for r in rows if r["method"] == method]
        pts.sort(key=lambda r: r["steps"] if method != "analytic" else r["order"])
        ax.loglog([r["ms"] for r in pts], [max(r[key], 1e-9) for r in pts], style, label=label)
        for r in pts:
            ax.annotate(str(r["steps"] if method != "analytic" else r["order"]),
                        (r["ms"], max(r[key], 1e-9)), textcoords="offset points", xytext=(4, 3),
                        fontsize=7)
    if key == "mae" and between:
        ax.axhline(between, ls="--", color="gray", lw=1)
        ax.annotate("the two references differ by this", (ax.get_xlim()[0] * 1.1, between * 1.15),
                    fontsize=7, color="gray")
    ax.set_xlabel("time over the frame's camera rays (ms, one thread)")
    ax.set_ylabel("relative mean absolute error")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
axes[0].legend(fontsize=8)
fig.suptitle("Volumetric single scattering on samples/scenes/fog_spot.json", fontsize=11)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
