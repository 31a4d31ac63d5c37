#!/usr/bin/env bash
# The renderer's throughput beside Embree's own primary-ray bound, one run, one machine:
# writes docs/results/performance-render.md (DOCS_DIR: there instead).
# Usage: bench/run_render.sh [BUILD_DIR] (default build).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
json=$(mktemp)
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
       "samples a pixel. Columns: single thread, and all cores (\"all\").", "",
       "- **EmbreeNearest**: the bound: the renderer's camera rays, nearest hit only (`rtcIntersect1`, no filter).",
       "- **EmbreeAllHits**: the same rays collecting every hit through the intersection filter (no shading).",
       "- **Flat**: the conventional render (every hit shaded and composited per ray, box filter).",
       "- **DeepRay** / **DeepReyes**: `deeprender` in each mode, up to the assembled deep image (not written).", ""]
for scene, r in rows.items():
    out += [f"## {scene}", "", "| stage | 1 thread | all | rate (1 thread) | rate (all) | share of the bound (1 thread) |",
            "|---|---|---|---|---|---|"]
    bound = r.get(("EmbreeNearest", "1"), {}).get("rays/s")
    for kind in ["EmbreeNearest", "EmbreeAllHits", "Flat", "DeepRay", "DeepReyes"]:
        a, b = r.get((kind, "1")), r.get((kind, "0"))
        if not a: continue
        unit = "micropolygons/s" if kind == "DeepReyes" else "rays/s"
        ra, rb = a.get(unit, 0), (b or {}).get(unit, 0)
        share = f"{ra / bound:.3f}" if bound and unit == "rays/s" else "-"
        out.append(f"| {kind} | {a['real_time']:.0f} ms | {b['real_time'] if b else 0:.0f} ms | {ra/1e6:.3g} M {unit} | {rb/1e6:.3g} M {unit} | {share} |")
    dr = r.get(("DeepRay", "1"))
    if dr:
        out += ["", f"Deep ray mode: {dr['hits/s']/1e6:.3g} M hits/s into the accumulator, {int(dr['samples'])} deep samples out."]
    out.append("")
open(sys.argv[2], "w").write("\n".join(out) + "\n")
print("\n".join(out))
PY
rm -f "$json"
