// --local: the farm job on this machine, without Slurm. The same tile.sh and merge.sh run as
// child processes, `slots` at a time; a frame's merge starts once all its tiles have ended (as
// Slurm's afterany dependency), so a failed tile fails its frame the same way.
#pragma once

#include "farm_plan.h"
#include "slurm.h"

namespace deepfarm {

/// Runs every task and merge of `plan` (OUT/scripts/tile.sh TASK THREADS, then
/// OUT/scripts/merge.sh LABEL THREADS) with at most `slots` processes at once, each given
/// `threadsPerTask` threads, tiles in task order; a frame's merge goes before the tiles still
/// waiting. Each process's own output goes to logs/local.tile.TASK.out or
/// logs/local.merge.LABEL.out. Returns when all have ended, whatever their status.
void runLocally(const Plan& plan, int slots, int threadsPerTask, bool quiet);

/// The same for `deepfarm resume`: only the work's tiles, the merges of only its frames and the
/// comps (comp.sh LABEL THREADS, after the frame's merge) of only its comps; a frame without a
/// tile to render merges (or comps) first. runLocally above runs every frame's comp when the
/// plan has --comp.
void runLocally(const Plan& plan, const ResumeWork& work, int slots, int threadsPerTask,
                bool quiet);

} // namespace deepfarm
