#!/usr/bin/env bash
# The whole test suite from a clean clone: installs what is missing, builds (Release), runs every
# test with CTest, then builds the test binaries again with AddressSanitizer +
# UndefinedBehaviorSanitizer and runs their tests there too: every library, renderer and file-level test (the
# tool process tests and the package test run in the Release pass only, to keep the suite short).
# DEEP_SKIP_SANITIZERS=1 skips the second pass.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
start=$(date +%s)
scripts/install-deps.sh
BUILD_DIR="$here/build" scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900
echo "run-tests: release suite passed in $(( $(date +%s) - start )) s"
if [ "${DEEP_SKIP_SANITIZERS:-0}" != 1 ]; then
  BUILD_DIR="$here/build-asan" BUILD_TYPE=RelWithDebInfo BUILD_TARGET="deep_test render_test" scripts/build.sh \
    -DDEEP_SANITIZE=address,undefined -DDEEP_BUILD_BENCH=OFF
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$here/scripts/lsan.supp \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 1800 -E '^(tool|package)[.]'
  echo "run-tests: sanitizer suite passed in $(( $(date +%s) - start )) s in all"
fi
