#!/usr/bin/env bash
# 100 frames x 4 tiles of a tiny scene through a one-node Slurm with MaxArraySize 16 and
# --max-running 1 (tests/farm/test-slurm-many.sh with 100 frames): prints the farm run's wall time
# and the checks. Too slow for the test suite on 2 cores; CTest runs 10 frames.
#   scripts/farm-many-frames.sh [BIN_DIR [FRAMES]]
here=$(cd "$(dirname "$0")/.." && pwd)
exec bash "$here/tests/farm/test-slurm-many.sh" "${1:-$here/build/bin}" "$(mktemp -d /tmp/deepfarm-many.XXXXXX)" "${2:-100}"
