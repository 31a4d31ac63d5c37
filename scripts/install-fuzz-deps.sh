#!/usr/bin/env bash
# Installs what the libFuzzer build (fuzz/, scripts/run-fuzzers.sh) needs on Debian 12 besides
# scripts/install-deps.sh: clang 14 and its runtime (libclang_rt.fuzzer, ASan, UBSan). Not part
# of the default build or test command. Idempotent: apt is not touched when nothing is missing.
set -euo pipefail
packages=(clang-14 libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-fuzz-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-fuzz-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
