#!/usr/bin/env bash
# deepfarm's faults on a real one-node Slurm: tests/farm/test-slurm-faults.sh (a killed renderer
# and resume, the node taken down and Slurm's requeue). Exits 77, a skip, when Slurm cannot run
# here. Arguments: BIN DATA SCRATCH.
exec bash "$(dirname "$0")/../farm/test-slurm-faults.sh" "$1" "$3"
