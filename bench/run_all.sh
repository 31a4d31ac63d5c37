#!/usr/bin/env bash
# Every comparison on this machine in one run, then docs/results/performance.md (tables and plots):
# read/write, flatten, merge and holdout against OpenEXR and oiiotool; scaling with samples per
# pixel and image size on one thread and all cores; peak memory against the decoded size; the
# renderer against Embree's bound; and every speed/accuracy trade, error against CPU time on one
# thread (docs/results/trades.md). Quick settings by default (the trades stage alone took 908 s on
# 2 cores at 6387fe8, the rest under 10 minutes); --full for the repetitions and sizes of the
# individual scripts.
#   bench/run_all.sh [BUILD_DIR] [--full]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${1:-$root/build}
full=0
[ "${2:-}" = --full ] && full=1
[ "${1:-}" = --full ] && { full=1; build=$root/build; }
start=$(date +%s)
cmake --build "$build" --parallel "$(nproc)" --target bench_io bench_io_memory bench_flatten bench_collapse \
  bench_render bench_ao_compare bench_scaling deeprender exrdeepflatten exrdeepmerge exrdeepholdout \
  exrdeepcollapse exrdeepdefocus > /dev/null
results=$build/performance_results
rm -rf "$results" && mkdir -p "$results/scratch" "$results/pages"
# Full runs write every page where it is kept (results in docs/results/, the measurements sections
# of the guides in docs/); quick runs write the individual pages beside the results (DOCS_DIR),
# leaving the full-run pages in place; docs/results/performance.md then carries this run's tables.
if [ $full = 1 ]; then unset DOCS_DIR; else export DOCS_DIR=$results/pages; fi
stage() { printf '%-40s' "$1"; }
done_in() { echo "$(( $(date +%s) - $1 )) s"; }

if [ $full = 1 ]; then quick=(); else quick=(--quick); fi
stage "scaling (spp, size, threads)"; s=$(date +%s)
"$build/bin/bench_scaling" "$results/scratch" "${quick[@]}" > "$results/scaling.jsonl"; done_in "$s"
stage "peak memory against decoded size"; s=$(date +%s)
for f in "$results"/scratch/scaling_*_8.exr; do
  for reader in libdeep openexr oiio; do "$build/bin/bench_io_memory" $reader "$f" >> "$results/memory.jsonl"; done
done; done_in "$s"
if [ $full = 1 ]; then io_env=(); fl_env=(); runs=7; dense=256x256; else
  io_env=(REPS=1 MIN_TIME=0.05); fl_env=(REPS=1 MIN_TIME=0.05); runs=3; dense=64x64; fi
stage "I/O against OpenEXR and OpenImageIO"; s=$(date +%s)
env "${io_env[@]}" bash "$here/run_io.sh" "$build" > "$results/io.log" 2>&1; done_in "$s"
stage "streamed tools on production frames"; s=$(date +%s)
if [ $full = 1 ]; then st_env=(); else st_env=(SIZES=512x288x8 PEER_TIMEOUT=120); fi
env "${st_env[@]}" OUT="${DOCS_DIR:-$root/docs/results}/performance-stream.md" \
  bash "$here/run_stream.sh" "$build" > "$results/stream.log" 2>&1; done_in "$s"
stage "flatten against OpenImageIO and OpenEXR"; s=$(date +%s)
env "${fl_env[@]}" bash "$here/run_flatten.sh" "$build" > "$results/flatten.log" 2>&1; done_in "$s"
stage "merge and holdout against oiiotool"; s=$(date +%s)
bash "$here/run_compositing.sh" "$build" $runs > "$results/compositing.log" 2>&1; done_in "$s"
stage "collapse trade"; s=$(date +%s)
if [ $full = 1 ]; then collapse_env=(); else collapse_env=(FILES="opendcx/dcx_random.exr openexr-images/LowResLeftView_Leaves.exr"); fi
env "${collapse_env[@]}" DENSE=$dense bash "$here/run_collapse.sh" "$build" > "$results/collapse.log" 2>&1; done_in "$s"
stage "renderer against Embree"; s=$(date +%s)
bash "$here/run_render.sh" "$build" > "$results/render.log" 2>&1; done_in "$s"
stage "HBAO against ray-traced AO"; s=$(date +%s)
if [ $full = 1 ]; then bash "$here/run_ao.sh" "$build" 160 256; else bash "$here/run_ao.sh" "$build" 80 64; fi > "$results/ao.log" 2>&1; done_in "$s"
stage "shadow maps against shadow rays"; s=$(date +%s)
if [ $full = 1 ]; then bash "$here/run_shadows.sh" "$build"; else bash "$here/run_shadows.sh" "$build" 100x56; fi > "$results/shadows.log" 2>&1; done_in "$s"
stage "indirect light against path tracing"; s=$(date +%s)
if [ $full = 1 ]; then bash "$here/run_indirect.sh" "$build"; else bash "$here/run_indirect.sh" "$build" 64x48 512; fi > "$results/indirect.log" 2>&1; done_in "$s"
# The trade report: every knob on one clock (CPU seconds, one thread; wall on all cores beside it).
# Quick and full runs both write it in place (docs/results/trades.md, trades/*.png): quick at the
# sizes trades_measure.py names (96x54 renders, 160x90 for the presets), full at twice those.
stage "trade report (every knob, one clock)"; s=$(date +%s)
if [ $full = 1 ]; then trade_scale=2; else trade_scale=1; fi
/usr/bin/python3 "$here/trades_measure.py" "$build/bin" "$results/trades.jsonl" --scale $trade_scale \
  > "$results/trades.log" 2>&1
# The raw lines are kept beside the page (each names the commit of its binaries).
cp "$results/trades.jsonl" "$root/docs/results/trades-results.jsonl"
/usr/bin/python3 "$here/trades_report.py" "$results/trades.jsonl" "$root/docs/results" \
  --note "Sizes: renders at $( [ $full = 1 ] && echo 192x108, the presets at 320x180 || echo 96x54, the presets at 160x90 ); $(date -u +%Y-%m-%d), $(nproc) cores, load average $(cut -d' ' -f1 /proc/loadavg) at the end. The raw lines are in trades-results.jsonl." \
  >> "$results/trades.log" 2>&1; done_in "$s"
# The skips' savings need two builds of deeprender, the commit that added them and the one before
# (SKIPS_NOW, SKIPS_BEFORE: their bin folders; SKIPS_NOTE names the commits on the page); without
# them the page is written beside the results, with today's times and no savings.
stage "skipped work (scene variants)"; s=$(date +%s)
if [ -n "${SKIPS_NOW:-}" ] && [ -n "${SKIPS_BEFORE:-}" ]; then
  /usr/bin/python3 "$here/skips_measure.py" "$SKIPS_NOW" "$root/docs/results/skips.md" \
    --before "$SKIPS_BEFORE" --reps 5 --note "${SKIPS_NOTE:-}" > "$results/skips.log" 2>&1
else
  /usr/bin/python3 "$here/skips_measure.py" "$build/bin" "$results/skips.md" > "$results/skips.log" 2>&1
fi
done_in "$s"
for extra in run_volume.sh run_defocus.sh; do
  if [ -f "$here/$extra" ] && [ $full = 1 ]; then
    stage "$extra"; s=$(date +%s); bash "$here/$extra" "$build" > "$results/$extra.log" 2>&1 || echo "(failed, see $results/$extra.log)"; done_in "$s"
  fi
done
/usr/bin/python3 "$here/performance_report.py" "$results" "$root/docs" "$(( $(date +%s) - start ))" "$full" \
  "${DOCS_DIR:-$root/docs/results}"
echo "wrote docs/results/performance.md in $(( $(date +%s) - start )) s"
