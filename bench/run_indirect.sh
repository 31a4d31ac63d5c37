#!/usr/bin/env bash
# Indirect light against a path-traced reference on samples/scenes/bleed_box.json: instant radiosity
# by VPL count, clamp (and its compensation) and VPL visibility (shadow rays or a cube map a VPL;
# also with the spot's direct light by shadow maps), the reference itself at fewer rays, in ray and
# micropolygon mode; and the environment's diffuse term (cosine-convolved map, spherical harmonics,
# fewer rays) against 1024 cosine-weighted rays a point under samples/textures/sky.exr. Every render
# goes through the deep stream (deeprender -o, exrdeepflatten); one thread each, timed in CPU
# seconds (user + system) so that other work on the machine does not enter the ratios. Writes
# docs/results/indirect.md (DOCS_DIR: there instead).
# Usage: bench/run_indirect.sh [BUILD_DIR] [WxH] [REFERENCE_RAYS]   (defaults: build 96x72 4096)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
res=${2:-96x72}
rays=${3:-4096}
bin="$build/bin"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene="$here/../samples/scenes/bleed_box.json"
# The environment scene: the same room and box, no spot, the lat-long sky.
/usr/bin/python3 - "$scene" "$here/../samples/textures/sky.exr" "$work/sky_room.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s.pop("lights"); s.pop("indirect")
s["environment"] = {"file": sys.argv[2], "intensity": 1}
json.dump(s, open(sys.argv[3], "w"))
PY
list="$work/runs.tsv"
render() { # SCENE MODE NAME ARGS...: renders deep, flattens, records the CPU seconds
  local sc=$1 mode=$2 name=$3; shift 3
  local line
  line=$(/usr/bin/time -f "cpu %U %S" "$bin/deeprender" "$sc" --resolution "$res" --mode "$mode" \
      --samples 4 --threads 1 -o "$work/$name.exr" --force -q "$@" 2>&1 | grep '^cpu ')
  "$bin/exrdeepflatten" "$work/$name.exr" -o "$work/$name.flat.exr" --no-depth --force -q
  rm -f "$work/$name.exr"
  printf '%s\t%s\t%s\t%s\n' "$mode" "$name" "$*" "$line" >> "$list"
  echo "$name: $line"
}
for mode in ray reyes; do
  render "$scene" $mode ${mode}_off --indirect off
  render "$scene" $mode ${mode}_ref --indirect path --indirect-samples "$rays"
  for n in 16 64 256; do render "$scene" $mode ${mode}_path$n --indirect path --indirect-samples $n; done
  for n in 32 64 128 256 512 1024; do render "$scene" $mode ${mode}_vpl$n --indirect vpl --vpls $n; done
  for c in 0 0.05 0.2 0.4; do render "$scene" $mode ${mode}_clamp$c --indirect vpl --vpls 256 --vpl-clamp $c; done
  for c in 0.1 0.4; do
    render "$scene" $mode ${mode}_comp$c --indirect vpl --vpls 256 --vpl-clamp $c --vpl-compensate 16
  done
  for r in 16 32 64 128; do
    render "$scene" $mode ${mode}_vplsm$r --indirect vpl --vpls 256 --vpl-shadows map --vpl-shadow-map-res $r
  done
  render "$scene" $mode ${mode}_vplsmb --indirect vpl --vpls 256 --vpl-shadows map --vpl-shadow-bias 0.01
  render "$scene" $mode ${mode}_vplmap --indirect vpl --vpls 256 --shadows map
done
env="$work/sky_room.json"
render "$env" ray env_ref --env-diffuse ray --env-rays 1024
for m in map sh; do render "$env" ray env_$m --env-diffuse $m; done
for n in 16 64 256; do render "$env" ray env_ray$n --env-diffuse ray --env-rays $n; done
/usr/bin/python3 "$here/indirect_report.py" "$work" "$list" "$res" "$rays" \
  "${DOCS_DIR:-$here/../docs/results}/indirect.md"
