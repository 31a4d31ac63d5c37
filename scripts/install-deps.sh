#!/usr/bin/env bash
# Installs the Debian 12 packages libdeep needs to build, test and benchmark, or with arguments
# exactly those packages instead (scripts/install-fuzz-deps.sh). Idempotent: packages already
# present are skipped, and apt is not touched at all when nothing is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libopenexr-dev libimath-dev openexr
  libdeflate-dev   # libdeep inflates ZIP/ZIPS deep chunks with it
  libopenimageio-dev openimageio-tools
  libembree-dev libglm-dev libtbb-dev
  libcli11-dev nlohmann-json3-dev libtinyobjloader-dev
  libcpp-httplib-dev zlib1g-dev libjs-three   # exrdeepview: its server, PNG encoding, the 3D view
  chromium chromium-driver python3-selenium   # exrdeepview's browser test (headless)
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-matplotlib
  pybind11-dev python3-dev python3-pytest python3-openimageio   # the Python module and its tests
  fonts-dejavu-core   # the main job's labels (oiiotool --text)
  slurmctld slurmd slurm-client munge   # deepfarm: its test runs a one-node cluster on 127.0.0.1
)

[ $# -gt 0 ] && packages=("$@")

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
