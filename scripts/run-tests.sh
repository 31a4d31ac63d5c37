#!/usr/bin/env bash
# The whole test suite from a clean clone: installs what is missing, builds (Release) and runs every
# test with CTest: library, renderer, file-level, tool process and package tests. The same tests
# under AddressSanitizer + UndefinedBehaviorSanitizer are scripts/run-sanitizers.sh (run before
# every merge; too long for this command's 15-minute budget).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
start=$(date +%s)
scripts/install-deps.sh
BUILD_DIR="$here/build" scripts/build.sh
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900
echo "run-tests: passed in $(( $(date +%s) - start )) s"
