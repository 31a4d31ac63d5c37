#!/usr/bin/env bash
# One highlight's energy over camera seeds: renders the pixels CROP of samples/scenes/everything.json
# (at 160x90) with seeds 0..N-1 for each LABEL:ARGS given (deeprender options; "ray:" for ray
# mode's defaults) and prints "label seed energy", the energy being the flattened specular AOV
# summed over the crop. docs/results/reyes-highlights.md divides it by the highlight's reference.
# Usage: bench/run_highlight_seeds.sh BUILD_DIR CROP N LABEL:ARGS...
#   e.g. bench/run_highlight_seeds.sh build 60,60,66,67 16 "ray:" "sample1:--mode reyes"
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$1 crop=$2 n=$3
shift 3
scene=$here/../samples/scenes/everything.json
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for spec in "$@"; do
  label=${spec%%:*} args=${spec#*:}
  for s in $(seq 0 $((n - 1))); do
    # shellcheck disable=SC2086
    "$build/bin/deeprender" "$scene" -o "$work/d.exr" --resolution 160x90 --aov specular \
      --crop "$crop" --seed "$s" --force --quiet $args
    "$build/bin/exrdeepflatten" "$work/d.exr" -o "$work/f.exr" --force > /dev/null
    /usr/bin/python3 - "$work/f.exr" "$label" "$s" <<'PY'
import sys
import OpenImageIO as oiio
buf = oiio.ImageBuf(sys.argv[1])
names = list(buf.spec().channelnames)
px = buf.get_pixels(oiio.FLOAT)
spec = px[:, :, [names.index(c) for c in ("specular.R", "specular.G", "specular.B")]].sum()
print(sys.argv[2], sys.argv[3], f"{spec:.4f}")
PY
  done
done
