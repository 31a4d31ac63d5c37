#!/usr/bin/env bash
# Deep time over flat time (ray and reyes) on every scene of samples/scenes, two builds side by
# side: for each scene Flat, DeepRay and DeepReyes on one thread (bench_render, CPU time of the
# rendering thread), the old build's bench_render then the new one's, REPS rounds. Prints a
# Markdown table (the lower CPU time of the rounds) and the machine's load.
# Usage: bench/run_render_ratios.sh OLD_BUILD NEW_BUILD (SCENES="a b": those only; REPS=1)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 2 ] || { echo "usage: $0 OLD_BUILD NEW_BUILD" >&2; exit 2; }
scenes=${SCENES:-$(cd "$here/../samples/scenes" && ls ./*.json | sed 's|^\./||; s|\.json$||')}
rows=$(mktemp)
for rep in $(seq "${REPS:-1}"); do
  for s in $scenes; do
    for side in old new; do
      build=$1; [ "$side" = new ] && build=$2
      BENCH_RENDER_SCENES=$s "$build/bin/bench_render" --benchmark_filter="^(Flat|DeepRay|DeepReyes)/$s/1/" \
        --benchmark_format=json 2>/dev/null |
        /usr/bin/python3 -c 'import json, os, sys
for b in json.load(sys.stdin)["benchmarks"]:
    print(sys.argv[1], sys.argv[2], b["name"].split("/")[0], b["cpu_time"], os.getloadavg()[0])' "$side" "$s" >> "$rows"
    done
  done
done
/usr/bin/python3 - "$rows" <<'PY'
import sys
best, loads = {}, []
for line in open(sys.argv[1]):
    side, scene, kind, cpu, load = line.split()
    key = (side, scene, kind)
    best[key] = min(best.get(key, float("inf")), float(cpu))
    loads.append(float(load))
scenes = list(dict.fromkeys(k[1] for k in best))
print("| scene | Flat old / new (ms) | DeepRay old / new | DeepReyes old / new | deep/flat ray old -> new | deep/flat reyes old -> new |")
print("|---|---|---|---|---|---|")
for s in scenes:
    g = lambda side, kind: best.get((side, s, kind), float("nan"))
    r = lambda side, kind: g(side, kind) / g(side, "Flat")
    print(f"| {s} | {g('old','Flat'):.4g} / {g('new','Flat'):.4g} | {g('old','DeepRay'):.4g} / {g('new','DeepRay'):.4g} | "
          f"{g('old','DeepReyes'):.4g} / {g('new','DeepReyes'):.4g} | {r('old','DeepRay'):.2f} -> {r('new','DeepRay'):.2f} | "
          f"{r('old','DeepReyes'):.2f} -> {r('new','DeepReyes'):.2f} |")
print(f"\nLoad average during the runs: {min(loads):.1f} to {max(loads):.1f}.")
PY
rm -f "$rows"
