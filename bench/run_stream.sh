#!/usr/bin/env bash
# Whole tools on production-size deep frames against their peers, side by side in one run: time
# and peak memory of exrdeepflatten against OpenEXR's own flatten (CompositeDeepScanLine through
# Imf::RgbaInputFile) and oiiotool --flatten; exrdeepmerge of three frames and exrdeepholdout of
# one by another against oiiotool --deepmerge / --deepholdout. Writes
# docs/results/performance-stream.md.
#   bench/run_stream.sh [BUILD_DIR]        default BUILD_DIR: build-bench beside this folder
# Environment: SIZES (default "1024x576x16 2048x1536x24": width x height x Poisson samples a
# pixel), THREADS (default 2), REPS (default 1: each command's best of REPS), PEERS_MAX_MB (skip a
# peer run whose inputs' decoded size is over this, default 9000: oiiotool holds every input
# whole, three 2.7 GB frames do not fit a 24 GB machine beside the rest), PEER_TIMEOUT (seconds
# before a peer's run is stopped and reported as "over", default 900), WORK (generated frames,
# default BUILD_DIR/stream_inputs; never committed), OPS (default "flatten merge holdout"), OUT
# (default docs/results/performance-stream.md), APPEND (set: add to the last run's results, so
# sizes can be run with different OPS and reported on one page), BASELINE (a bin folder of another
# build: each libdeep tool run is repeated with its tool from there, as "libdeep baseline", right
# after ours, so a change is measured against its parent in the same run). The holdout is also
# run with --method average and --method front (approximations, not exact), as "libdeep
# --method average" and "libdeep --method front".
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build-bench}
sizes=${SIZES:-1024x576x16 2048x1536x24}
threads=${THREADS:-2}
reps=${REPS:-1}
peers_max=${PEERS_MAX_MB:-9000}
peer_timeout=${PEER_TIMEOUT:-900}
work=${WORK:-$build/stream_inputs}
out=${OUT:-$root/docs/results/performance-stream.md}
ops=${OPS:-flatten merge holdout}
baseline=${BASELINE:-}
want() { case " $ops " in *" $1 "*) return 0 ;; esac; return 1; }

if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" --target bench_stream exrdeepflatten exrdeepmerge exrdeepholdout
bin=$build/bin
mkdir -p "$work"
results=$work/results.jsonl
[ -n "${APPEND:-}" ] || : >"$results"

# run LABEL SIZE TOOL CMD...: best of REPS by wall time; one JSON line. A peer stopped after
# PEER_TIMEOUT seconds is recorded as "over" that time.
run() {
  local op=$1 size=$2 tool=$3; shift 3
  local best="" limit=""
  case $tool in libdeep*) ;; *) limit="timeout $peer_timeout" ;; esac
  for _ in $(seq "$reps"); do
    rm -f "$work/out.exr"
    local rc=0
    /usr/bin/time -f "%e %U %S %M" -o "$work/time.txt" $limit "$@" >/dev/null 2>"$work/err.txt" || rc=$?
    if [ "$rc" = 124 ]; then
      echo "{\"op\": \"$op\", \"size\": \"$size\", \"tool\": \"$tool\", \"over\": $peer_timeout}" >>"$results"
      echo "$op $size $tool: stopped after $peer_timeout s" >&2
      return 0
    fi
    if [ "$rc" != 0 ]; then
      echo "failed: $*" >&2; cat "$work/err.txt" >&2; return 1
    fi
    read -r wall user sys kb <"$work/time.txt"
    if [ -z "$best" ] || awk "BEGIN{exit !($wall < ${best%% *})}"; then best="$wall $user $sys $kb"; fi
  done
  read -r wall user sys kb <<<"$best"
  echo "{\"op\": \"$op\", \"size\": \"$size\", \"tool\": \"$tool\", \"wall\": $wall, \"cpu\": $(awk "BEGIN{print $user+$sys}"), \"peak_mb\": $(awk "BEGIN{print $kb/1024}")}" >>"$results"
  echo "$op $size $tool: $wall s, $(awk "BEGIN{print int($kb/1024)}") MB" >&2
}

# ours OP SIZE TOOL ARGS...: our tool from $bin, then (with BASELINE) the same from there.
ours() {
  local op=$1 size=$2 tool=$3; shift 3
  run "$op" "$size" libdeep "$bin/$tool" "$@"
  [ -z "$baseline" ] || run "$op" "$size" "libdeep baseline" "$baseline/$tool" "$@"
}

for size in $sizes; do
  IFS=x read -r w h spp <<<"$size"
  seeds=1
  want merge && seeds="1 2 3"
  want holdout && [ "$seeds" = 1 ] && seeds="1 2"
  for seed in $seeds; do
    f=$work/frame_${size}_$seed.exr
    [ -f "$f" ] || { echo "making $f" >&2; "$bin/bench_stream" --make "$f" "$w" "$h" "$spp" "$seed"; }
  done
  a=$work/frame_${size}_1.exr b=$work/frame_${size}_2.exr c=$work/frame_${size}_3.exr
  # Decoded size of one frame: 36 bytes a sample in memory (Z, ZBack, mask, flags, RGBA floats).
  mb=$(awk "BEGIN{print int($w*$h*$spp*36/1e6)}")
  o=$work/out.exr
  if want flatten; then
    ours flatten "$size" exrdeepflatten "$a" -o "$o" --force --quiet --threads "$threads"
    run flatten "$size" openexr "$bin/bench_stream" --openexr "$a" "$o" "$threads"
    run flatten "$size" oiiotool oiiotool --threads "$threads" "$a" --flatten -o "$o"
  fi
  if want merge; then
    ours merge "$size" exrdeepmerge "$a" "$b" "$c" -o "$o" --force --quiet --threads "$threads"
    if [ $((mb * 3)) -le "$peers_max" ]; then
      run merge "$size" oiiotool oiiotool --threads "$threads" "$a" "$b" --deepmerge "$c" --deepmerge -o "$o"
    fi
  fi
  if want holdout; then
    ours holdout "$size" exrdeepholdout "$a" "$b" -o "$o" --force --quiet --threads "$threads"
    # The approximations (HoldoutMethod::Averaged, ::AtFront), not exact: docs/compositing.md
    # has their error.
    for method in average front; do
      run holdout "$size" "libdeep --method $method" "$bin/exrdeepholdout" "$a" "$b" -o "$o" \
        --force --quiet --threads "$threads" --method "$method"
    done
    if [ $((mb * 2)) -le "$peers_max" ]; then
      run holdout "$size" oiiotool oiiotool --threads "$threads" "$a" "$b" --deepholdout -o "$o"
    fi
  fi
done
rm -f "$work/out.exr"

/usr/bin/python3 - "$results" "$out" "$threads" "$reps" "$work" <<'PY'
import json, sys, os, datetime, subprocess
results, out, threads, reps, work = sys.argv[1:6]
rows = [json.loads(l) for l in open(results)]
def samples(size):
    w, h, spp = (int(v) for v in size.split("x"))
    return w, h, spp
lines = ["# Streaming: whole tools on production-size frames", "",
         "Generated by `bench/run_stream.sh` on %s (%s, %d logical cores; THREADS=%s, best of REPS=%s). "
         "Frames made by `bench_stream --make` (per pixel Poisson-distributed samples, half of them "
         "hard surfaces (one in ten with a half-pixel mask), half volumes whose depth ranges overlap; RGBA HALF, ZIPS). "
         "Wall and CPU seconds and peak resident memory of the whole process (`/usr/bin/time`), each "
         "tool run by itself, all in one run of the script. OpenEXR's flatten is "
         "Imf::RgbaInputFile (CompositeDeepScanLine), which ignores masks and composites overlapping "
         "volumes approximately; its figures are the bound to beat, not a correct answer." % (
             datetime.date.today().isoformat(),
             subprocess.run(["sh", "-c", "lscpu | sed -n 's/^Model name: *//p'"], capture_output=True, text=True).stdout.strip() or "cpu",
             os.cpu_count(), threads, reps), ""]
for size in dict.fromkeys(r["size"] for r in rows):
    w, h, spp = samples(size)
    f = os.path.join(work, "frame_%s_1.exr" % size)
    mb = os.path.getsize(f) / 1e6 if os.path.exists(f) else 0
    lines += ["## %d x %d, Poisson %d samples a pixel (%.0f MB a file)" % (w, h, spp, mb), "",
              "| operation | tool | wall s | CPU s | peak MB | wall / libdeep | CPU / libdeep | peak / libdeep |",
              "|---|---|---:|---:|---:|---:|---:|---:|"]
    for op in dict.fromkeys(r["op"] for r in rows if r["size"] == size):
        ours = next(r for r in rows if r["size"] == size and r["op"] == op and r["tool"] == "libdeep")
        for r in (r for r in rows if r["size"] == size and r["op"] == op):
            if "over" in r:
                lines.append("| %s | %s | over %d (stopped) | | | over %.0f | | |" % (
                    op, r["tool"], r["over"], r["over"] / ours["wall"]))
                continue
            lines.append("| %s | %s | %.2f | %.2f | %.0f | %.2f | %.2f | %.2f |" % (
                op, r["tool"], r["wall"], r["cpu"], r["peak_mb"], r["wall"] / ours["wall"],
                r["cpu"] / ours["cpu"], r["peak_mb"] / ours["peak_mb"]))
    lines.append("")
open(out, "w").write("\n".join(lines))
print("wrote", out)
PY
