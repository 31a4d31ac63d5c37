#!/usr/bin/env bash
# Times exrdeepmerge and exrdeepholdout against oiiotool --deepmerge and --deepholdout on the
# same inputs, alternating the two in one run, and writes docs/results/performance-compositing.md
# (DOCS_DIR: there instead) with the medians and their ratios.
# Usage: bench/run_compositing.sh [BUILD_DIR] [RUNS]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
runs=${2:-7}
data=$here/../shared/data/openexr-images
bin=$build/bin
[ -x "$bin/exrdeepmerge" ] || { echo "build first: $bin/exrdeepmerge missing" >&2; exit 1; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
balls=$data/LowResLeftView_Balls.exr leaves=$data/LowResLeftView_Leaves.exr trunks=$data/LowResLeftView_Trunks.exr
samples() { "$bin/exrdeepinfo" --json "$@" | python3 -c "import json,sys; print(sum(json.loads(l)['samples'] for l in sys.stdin))"; }

# time_ms CMD...: wall time of one run in milliseconds.
time_ms() { local s=$(date +%s%N); "$@" > /dev/null 2>&1; echo $(( ($(date +%s%N) - s) / 1000000 )); }
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

declare -A ours theirs
cases=(merge3 holdout)
for ((r = 0; r < runs; r++)); do
  ours[merge3]+="$(time_ms "$bin/exrdeepmerge" "$balls" "$leaves" "$trunks" -o "$scratch/m.exr" --force) "
  theirs[merge3]+="$(time_ms oiiotool "$balls" "$leaves" --deepmerge "$trunks" --deepmerge -o "$scratch/o.exr") "
  ours[holdout]+="$(time_ms "$bin/exrdeepholdout" "$balls" "$leaves" -o "$scratch/h.exr" --force) "
  theirs[holdout]+="$(time_ms oiiotool "$balls" "$leaves" --deepholdout -o "$scratch/oh.exr") "
done
n_merge=$(samples "$balls" "$leaves" "$trunks")
n_holdout=$(samples "$balls" "$leaves")
out=${DOCS_DIR:-$here/docs/results}/performance-compositing.md
{
  echo "# Merge and holdout against oiiotool"
  echo
  echo "Whole tools, read + operate + write (ZIPS), on Weta's LowResLeftView passes (1024x576), run"
  echo "alternately $runs times each in one run; medians. Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)."
  echo "Command: \`bench/run_compositing.sh\`."
  echo
  echo "| work | samples in | libdeep (ms) | oiiotool (ms) | libdeep / oiiotool | libdeep Msamples/s |"
  echo "|---|---|---|---|---|---|"
  for c in "${cases[@]}"; do
    mo=$(tr ' ' '\n' <<< "${ours[$c]}" | grep . | median)
    mt=$(tr ' ' '\n' <<< "${theirs[$c]}" | grep . | median)
    n=$([ "$c" = merge3 ] && echo "$n_merge" || echo "$n_holdout")
    label=$([ "$c" = merge3 ] && echo "merge Balls + Leaves + Trunks" || echo "hold Balls out by Leaves")
    python3 -c "print('| $label | $n | $mo | $mt | %.2f | %.1f |' % ($mo / $mt, $n / ($mo / 1000) / 1e6))"
  done
  echo
  echo "The two do different work on the holdout: oiiotool's \`--deepholdout\` cuts each pixel at the"
  echo "holdout's first opaque sample, libdeep's holdout attenuates every sample by the holdout's"
  echo "transmittance per subpixel (docs/compositing.md). The merges are the same work: every sample"
  echo "of every input, sorted per pixel."
} > "$out"
cat "$out"
