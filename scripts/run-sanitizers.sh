#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer), in its own
# build directory: every library, renderer, deepfarm and file-level test (deep_test, deep_oiio_test,
# render_test, farm_test; the tool process tests and the package test run in the Release suite
# only). Run it before every merge: it does not fit in the default test command's 15-minute budget
# (its build alone takes about 10 minutes on 2 cores), so scripts/run-tests.sh leaves it out.
# docs/robustness.md has its last result.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
start=$(date +%s)
scripts/install-deps.sh
BUILD_DIR="$here/build-asan" BUILD_TYPE=RelWithDebInfo BUILD_TARGET="deep_test deep_oiio_test render_test farm_test" scripts/build.sh \
  -DDEEP_SANITIZE=address,undefined -DDEEP_BUILD_BENCH=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$here/scripts/lsan.supp \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 1800 -E '^(tool|package)[.]'
echo "run-sanitizers: passed in $(( $(date +%s) - start )) s"
