#!/usr/bin/env bash
# Many small frames on a real one-node Slurm with MaxArraySize 16: tests/farm/test-slurm-many.sh
# with 10 frames (the 100-frame run is scripts/farm-many-frames.sh). Exits 77, a skip, when Slurm
# cannot run here. Arguments: BIN DATA SCRATCH.
exec bash "$(dirname "$0")/../farm/test-slurm-many.sh" "$1" "$3" 10
