#!/usr/bin/env bash
# Configures and builds the library alone in a scratch folder, with every optional part off and
# every optional dependency made unfindable (CMAKE_DISABLE_FIND_PACKAGE_<name>): a library-only
# build must need OpenEXR, Imath, oneTBB and libdeflate and nothing else.
#   library_alone.sh SOURCE_DIR SCRATCH_DIR
set -euo pipefail
src=$1 scratch=$2
rm -rf "$scratch" && mkdir -p "$scratch"
optional=(OpenImageIO embree glm tinyobjloader nlohmann_json CLI11 GTest benchmark pybind11 Python3)
args=(-DDEEP_BUILD_TOOLS=OFF -DDEEP_BUILD_RENDERER=OFF -DDEEP_BUILD_TESTS=OFF -DDEEP_BUILD_BENCH=OFF
      -DDEEP_BUILD_PYTHON=OFF -DDEEP_BUILD_SAMPLES=OFF -DDEEP_BUILD_FUZZERS=OFF -DCMAKE_BUILD_TYPE=Release)
for p in "${optional[@]}"; do args+=("-DCMAKE_DISABLE_FIND_PACKAGE_$p=ON"); done
generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
if ! cmake -S "$src" -B "$scratch" "${generator[@]}" "${args[@]}" > "$scratch/configure.log" 2>&1; then
  cat "$scratch/configure.log"
  echo "library_alone: the library-only configure failed (log above)"
  exit 1
fi
cmake --build "$scratch" --target deep --parallel "$(nproc)" > "$scratch/build.log" 2>&1 ||
  { tail -30 "$scratch/build.log"; echo "library_alone: the library alone did not build"; exit 1; }
# Nothing beyond the library was configured: no tool, renderer, test or benchmark target exists.
targets=$(cmake --build "$scratch" --target help 2>/dev/null | grep -Eo '(exrdeep[a-z]+|deeprender[a-z_]*|deep_test|bench_[a-z_]+|deeptools|libdeep_python)' | sort -u || true)
if [ -n "$targets" ]; then
  echo "library_alone: a library-only configure still defines: $targets"
  exit 1
fi
ls "$scratch"/lib/libdeep.* > /dev/null
echo "library_alone: configured with only OpenEXR, Imath, oneTBB and libdeflate, built libdeep ($(ls "$scratch"/lib/libdeep.*))"
