#!/usr/bin/env bash
# Configures and builds libdeep in BUILD_DIR (default build/), Release unless told otherwise.
# Extra arguments go to CMake's configure step; BUILD_TARGET builds one target only.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  mkdir -p "$build"
  cmake -S "$here" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" > "$build/configure.log" 2>&1 ||
    { cat "$build/configure.log"; exit 1; }
fi
if [ -n "${BUILD_TARGET:-}" ]; then
  # shellcheck disable=SC2086 # a space-separated list of targets
  cmake --build "$build" --parallel "$(nproc)" --target $BUILD_TARGET
else
  cmake --build "$build" --parallel "$(nproc)"
fi
