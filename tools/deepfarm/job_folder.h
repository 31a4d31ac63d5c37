// The output folder of a job: made ready for a new submission, and farm.json saved into it.
#pragma once

#include "farm_plan.h"

namespace deepfarm {

/// Makes the plan's folder ready: a previous job there (a farm.json) is replaced only with
/// `force`, and never while its Slurm jobs are still queued or running (squeue says so); its
/// tiles, logs, status files, scripts and tasks.tsv are removed. A frame output already there
/// needs `force` too. Each refusal throws deep::Error with a one-line reason.
void prepareFolder(const Plan& plan, bool force);

/// Writes OUT/farm.json atomically (a reader never sees half of it).
void savePlan(const Plan& plan);

} // namespace deepfarm
