#!/usr/bin/env bash
# Times the same tool runs with the tools of two builds, alternating A and B in one run so that
# both see the same machine, and prints each run's median wall time and the ratio B / A. For
# changes that must not cost speed (a refactoring): build the commit before into another folder,
# then
#   bench/run_ab.sh OLD_BUILD/bin build/bin [REPEATS]      (default 5 repeats, one thread)
# ONLY=REGEX runs only the runs whose name matches.
# Inputs are rendered and merged first with B's tools into a scratch folder (not committed).
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BIN_A BIN_B [REPEATS]" >&2; exit 2; }
a=$(cd "$1" && pwd) b=$(cd "$2" && pwd) repeats=${3:-5}
here=$(cd "$(dirname "$0")/.." && pwd)
data=$(realpath "${DEEP_SHARED_DATA:-$here/../shared/data}")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
q=(--force --threads 1)
"$b/deeprender" "$here/samples/scenes/comp_set.json" -o set.exr --aov id --force --quiet
"$b/deeprender" "$here/samples/scenes/comp_character.json" --mode reyes -o character.exr --aov id --force --quiet
"$b/exrdeepmerge" set.exr character.exr -o comp.exr --force
weta=$data/openexr-images
"$b/exrdeepmerge" "$weta/LowResLeftView_Balls.exr" "$weta/LowResLeftView_Leaves.exr" \
  "$weta/LowResLeftView_Trunks.exr" -o weta.exr --force

runs=(
  "flatten weta|exrdeepflatten weta.exr -o out.exr --filter gaussian"
  "flatten comp|exrdeepflatten comp.exr -o out.exr"
  "merge --tidy|exrdeepmerge set.exr character.exr -o out.exr --tidy"
  "holdout|exrdeepholdout set.exr character.exr -o out.exr"
  "transform rotate|exrdeeptransform weta.exr -o out.exr --rotate 7.5"
  "transform box|exrdeeptransform set.exr -o out.exr --scale 0.75 --filter box"
  "collapse recommended|exrdeepcollapse weta.exr -o out.exr --preset recommended"
  "collapse K=4|exrdeepcollapse set.exr -o out.exr --max-samples 4"
  "defocus|exrdeepdefocus comp.exr -o out.exr --focal-length 52.3 --filmback 36 --fstop 2 --focus-distance 6.2 --scene-unit 0.1 --quality 2"
  "render ray|deeprender $here/samples/scenes/comp_set.json -o out.exr --resolution 160x90"
)
seconds() { # BIN COMMAND...
  local bin=$1; shift
  local tool=$1; shift
  local t0 t1
  t0=$(date +%s%N)
  "$bin/$tool" "$@" "${q[@]}" > /dev/null 2>&1
  t1=$(date +%s%N)
  echo $(( (t1 - t0) / 1000000 ))
}
median() { sort -n | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
printf '| run | A median (ms) | B median (ms) | B / A |\n|---|---|---|---|\n'
for r in "${runs[@]}"; do
  name=${r%%|*} cmd=${r#*|}
  [[ -z "${ONLY:-}" || "$name" =~ ${ONLY:-} ]] || continue
  # shellcheck disable=SC2086 # the command's words
  set -- $cmd
  ta=() tb=()
  for _ in $(seq "$repeats"); do
    ta+=("$(seconds "$a" "$@")")
    tb+=("$(seconds "$b" "$@")")
  done
  ma=$(printf '%s\n' "${ta[@]}" | median) mb=$(printf '%s\n' "${tb[@]}" | median)
  printf '| %s | %s | %s | %.3f |\n' "$name" "$ma" "$mb" "$(awk -v a="$ma" -v b="$mb" 'BEGIN {print b / a}')"
done
