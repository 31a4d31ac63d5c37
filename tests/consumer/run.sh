#!/usr/bin/env bash
# Installs the built library into a scratch prefix, then configures, builds and runs an outside
# project against it with find_package(libdeep); the program writes its files into the scratch
# folder.
set -euo pipefail
build=$1 scratch=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$scratch" && mkdir -p "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" --component Unspecified > "$scratch/install.log"
cmake -S "$here" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" > "$scratch/configure.log"
cmake --build "$scratch/build" > "$scratch/build.log"
"$scratch/build/consumer" "$scratch"
