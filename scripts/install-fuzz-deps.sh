#!/usr/bin/env bash
# Installs what the libFuzzer build (fuzz/, scripts/run-fuzzers.sh) needs on Debian 12 besides
# scripts/install-deps.sh: clang 14 and its runtime (libclang_rt.fuzzer, ASan, UBSan). Not part
# of the default build or test command. Idempotent: apt is not touched when nothing is missing.
set -euo pipefail
exec "$(dirname "$0")/install-deps.sh" clang-14 libclang-rt-14-dev
