#!/usr/bin/env bash
# The fog validation (bench/run_defocus.sh's fog part) on inputs rendered with a colour tolerance
# for the renderer's collapse (deeprender --color-tolerance), with and without the media cut at
# the depths 1.25^k; prints a markdown table for docs/defocus.md ("The far slab: a colour
# tolerance"). Truths are rendered once into DIR and reused when present.
#   bench/run_fog_color_tolerance.sh BUILD_DIR DIR [TOLERANCE...]   default: 0.002 0.005 0.01
# Environment: THREADS (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
scenes=$here/../samples/scenes
bin=$1/bin
dir=$2
shift 2
tols=${*:-0.002 0.005 0.01}
threads=${THREADS:-2}
mkdir -p "$dir"
render="$bin/deeprender --threads $threads --force -q"
[ -f "$dir/fog_pinhole_2x.exr" ] ||
  $render "$scenes/defocus_fog_pinhole.json" --flat "$dir/fog_pinhole_2x.exr" --resolution 320x180
[ -f "$dir/fog_2x.exr" ] ||
  $render "$scenes/defocus_fog_lens.json" --flat "$dir/fog_2x.exr" --resolution 320x180
[ -f "$dir/fog_2x_seed1.exr" ] ||
  $render "$scenes/defocus_fog_lens.json" --flat "$dir/fog_2x_seed1.exr" --resolution 320x180 --seed 1
results=$dir/results.jsonl
: >"$results"
for cuts in 0 0.25; do
  for tol in none $tols; do
    label="ratio${cuts}_tol${tol}"
    extra=()
    [ "$tol" = none ] || extra+=(--color-tolerance "$tol")
    [ "$cuts" = 0 ] || extra+=(--volume-depth-ratio "$cuts")
    $render "$scenes/defocus_fog_pinhole.json" -o "$dir/$label.exr" --aov id "${extra[@]}"
    "$bin/bench_defocus" --label "$label" --scene "$scenes/defocus_fog_lens.json" \
      --pinhole "$dir/$label.exr" --truth "$dir/fog_2x.exr" --truth2 "$dir/fog_2x_seed1.exr" \
      --pinhole-truth "$dir/fog_pinhole_2x.exr" --truth-scale 2 --band fog --threads "$threads" \
      >>"$results"
  done
done
/usr/bin/python3 - "$results" <<'PY'
import json, sys
rows = {}
for line in open(sys.argv[1]):
    r = json.loads(line)
    d = rows.setdefault(r["label"], {})
    if r["method"] == "truth-noise": d["noise"] = r["edge_mean"]
    if r["method"] == "input-floor": d["floor"] = r["edge_mean"]
    if r["method"] == "deep-scatter" and r.get("quality") == 8:
        d.update(deep=r["edge_mean"], samples=r["input_samples"], band=r["band_pixels"])
print("| depth ratio | colour tolerance | input samples | input vs 2x pinhole (band) | deep defocus (band) | x noise |")
print("|---:|---:|---:|---:|---:|---:|")
for label, d in rows.items():
    ratio, tol = label[5:].split("_tol")
    print(f"| {ratio} | {tol} | {d['samples']:,} | {d['floor']:.3g} | {d['deep']:.3g} | "
          f"{d['deep'] / d['noise']:.2f}x |")
PY
