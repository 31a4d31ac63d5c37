#!/usr/bin/env bash
# The renderer's throughput beside Embree's own primary-ray bound, one run, one machine:
# writes docs/results/performance-render.md (DOCS_DIR: there instead).
# Usage: bench/run_render.sh [BUILD_DIR] (default build).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
json=$(mktemp)
# SCENES: the sample scenes measured (default intersection, motion, fog_spot, everything).
BENCH_RENDER_SCENES=${SCENES:-intersection,motion,fog_spot,everything} \
  "$build/bin/bench_render" --benchmark_min_time=0.01 --benchmark_format=json > "$json"
/usr/bin/python3 - "$json" "${DOCS_DIR:-$here/../docs/results}/performance-render.md" <<'PY'
import json, os, platform, sys
d = json.load(open(sys.argv[1]))
rows = {}
for b in d["benchmarks"]:
    kind, rest = b["name"].split("/", 1)
    scene, threads = rest.split("/")[0], rest.split("/")[1]
    rows.setdefault(scene, {})[(kind, threads)] = b
threads_all = str(os.cpu_count())
out = ["# Renderer throughput", "",
       "Measured by `bench/run_render.sh` (Google Benchmark `bench_render`, wall clock, one run each) on",
       f"{d['context'].get('num_cpus')} cores, {platform.machine()}, load average {os.getloadavg()[0]:.1f}, "
       f"{d['context'].get('date', '')}. Scenes from samples/scenes at their own resolution, 64 camera",
       "samples a pixel. Columns: wall time on a single thread and on all cores (\"all\"), and the",
       "single thread's CPU time (the rendering thread's: on a shared machine the steadier figure,",
       "which the share of the bound and the deep/flat ratios use); rates from the wall times.", "",
       "- **EmbreeNearest**: the bound: the renderer's camera rays, nearest hit only (`rtcIntersect1`, no filter).",
       "- **EmbreeAllHits**: the same rays collecting every hit through the intersection filter (no shading).",
       "- **Flat**: the conventional render (every hit shaded and composited per ray, box filter).",
       "- **DeepRay** / **DeepReyes**: `deeprender` in each mode, up to the assembled deep image (not written).", ""]
for scene, r in rows.items():
    out += [f"## {scene}", "", "| stage | 1 thread | all | CPU (1 thread) | rate (1 thread) | rate (all) | share of the bound (1 thread, CPU) |",
            "|---|---|---|---|---|---|---|"]
    nearest = r.get(("EmbreeNearest", "1"))
    for kind in ["EmbreeNearest", "EmbreeAllHits", "Flat", "DeepRay", "DeepReyes"]:
        a, b = r.get((kind, "1")), r.get((kind, "0"))
        if not a: continue
        unit = "micropolygons/s" if kind == "DeepReyes" else "rays/s"
        ra, rb = a.get(unit, 0), (b or {}).get(unit, 0)
        share = f"{nearest['cpu_time'] / a['cpu_time']:.3f}" if nearest and unit == "rays/s" else "-"
        out.append(f"| {kind} | {a['real_time']:.0f} ms | {b['real_time'] if b else 0:.0f} ms | {a['cpu_time']:.0f} ms | {ra/1e6:.3g} M {unit} | {rb/1e6:.3g} M {unit} | {share} |")
    dr = r.get(("DeepRay", "1"))
    if dr:
        out += ["", f"Deep ray mode: {dr['hits/s']/1e6:.3g} M hits/s into the accumulator, {int(dr['samples'])} deep samples out."]
    fl = r.get(("Flat", "1"))
    if fl:
        ratios = [f"{kind} {r[(kind, '1')]['cpu_time'] / fl['cpu_time']:.2f}"
                  for kind in ["DeepRay", "DeepReyes"] if (kind, "1") in r]
        out += ["", "Deep time / flat time (1 thread, CPU): " + ", ".join(ratios) + "."]
    out.append("")
open(sys.argv[2], "w").write("\n".join(out) + "\n")
print("\n".join(out))
PY
rm -f "$json"
