#!/usr/bin/env bash
# deepfarm through a real one-node Slurm on 127.0.0.1: tests/farm/test-slurm-farm.sh (it installs
# Slurm if missing and exits 77, a skip, when it cannot start it). Arguments: BIN DATA SCRATCH.
exec bash "$(dirname "$0")/../farm/test-slurm-farm.sh" "$1" "$3"
