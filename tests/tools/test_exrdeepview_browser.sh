#!/usr/bin/env bash
# exrdeepview in a real browser: headless Chromium driven by Selenium opens the page on
# samples/intersection.exr, clicks a pixel where the two objects intersect, checks the sample table
# and the flattened values against `exrdeepinfo --pixel --json`, toggles legacy and a depth slice,
# runs A/B on OpenDCX's two paper cases, and saves screenshots that must not be blank.
# Skips (77) only when Chromium, its driver or Selenium cannot be found.
source "$(dirname "$0")/lib.sh"
py=/usr/bin/python3
chromium=$(command -v chromium || command -v chromium-browser || true)
driver=$(command -v chromedriver || true)
if [ -z "$chromium" ] || [ -z "$driver" ] || ! "$py" -c "import selenium" 2> /dev/null; then
  echo "skipped: needs chromium, chromium-driver and python3-selenium (scripts/install-deps.sh)"
  exit 77
fi
"$BIN/exrdeepinfo" "$SOURCE/samples/intersection.exr" --pixel 96,34 --json > "$SCRATCH/pixel.json"
"$BIN/exrdeepview" "$SOURCE/samples/intersection.exr" "$DATA/opendcx/dcx_paper_caseA.exr" \
  "$DATA/opendcx/dcx_paper_caseB.exr" --port 0 > "$SCRATCH/url.txt" 2> "$SCRATCH/stderr.txt" &
pid=$!
trap 'kill $pid 2> /dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$SCRATCH/url.txt" ] && break; sleep 0.1; done
check "browser checks" "$py" "$SOURCE/tests/tools/exrdeepview_browser.py" "$(head -1 "$SCRATCH/url.txt")" \
  "$SCRATCH/pixel.json" "$SCRATCH" "$chromium" "$driver"
kill -INT $pid; wait $pid || true; trap - EXIT
finish
