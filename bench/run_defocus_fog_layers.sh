#!/usr/bin/env bash
# The fog validation's error split by depth layer (docs/defocus.md, "The fog band's error by depth
# layer"): renders the parts of bench/defocus_fog_layers.py (pinhole deep, and the thin-lens
# --flat ground truth at 2x with two seeds), defocuses each pinhole render with the bench's lens
# and prints the table of bench/fog_layers_report.py.
#   bench/run_defocus_fog_layers.sh [BUILD_DIR] [WORK_DIR]   defaults: build, a temporary folder
# Environment: DEFOCUS_ARGS (more exrdeepdefocus options), RENDER_ARGS (more deeprender options
# for the pinhole renders), PARTS (default "near mid far surfaces all"). Existing renders in
# WORK_DIR are kept (delete them to render again).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build}
work=${2:-$(mktemp -d)}
mkdir -p "$work"
bin=$build/bin
/usr/bin/python3 "$here/defocus_fog_layers.py" "$work"
render="$bin/deeprender --quiet --force"
for p in ${PARTS:-near mid far surfaces all}; do
  [ -f "$work/${p}_pin.exr" ] || $render "$work/fog_${p}_pinhole.json" -o "$work/${p}_pin.exr" --aov id ${RENDER_ARGS:-}
  [ -f "$work/${p}_t0.exr" ] || $render "$work/fog_${p}_lens.json" --flat "$work/${p}_t0.exr" --resolution 320x180
  [ -f "$work/${p}_t1.exr" ] || $render "$work/fog_${p}_lens.json" --flat "$work/${p}_t1.exr" --resolution 320x180 --seed 1
  "$bin/exrdeepflatten" --force --no-depth "$work/${p}_pin.exr" -o "$work/${p}_flat.exr"
  # shellcheck disable=SC2086
  "$bin/exrdeepdefocus" --focal-length 85 --filmback 36 --fstop 1.4 --focus-distance 4 \
    ${DEFOCUS_ARGS:-} "$work/${p}_pin.exr" -o "$work/${p}_def.exr" --force
done
/usr/bin/python3 "$here/fog_layers_report.py" "$work"
