// `deepfarm resume`: what a finished job still needs (tiles whose status is missing or not 0, and
// the merges of their frames) and how that is put back in the queue. Tiles that succeeded are
// never touched, so their files keep their bytes, inode and time.
#pragma once

#include "farm_plan.h"
#include "slurm.h"

#include <string>
#include <vector>

namespace deepfarm {

/// From the status files alone: every tile without a status 0 (in task order), and every frame
/// that has such a tile or whose merge has no status 0.
ResumeWork resumeWork(const Plan& plan);

/// One line: "resume: nothing to do, every frame is done", or "resume would render 3 tiles again
/// (frame 0002: r0c0 r1c1; frame 0005: r0c1) and merge 2 frames (0002, 0005)".
std::string describeResume(const Plan& plan, const ResumeWork& work);

/// The Slurm jobs of the plan (tile arrays and merges, first submission and resumed) that squeue
/// says are still queued or running.
std::vector<std::string> activeJobs(const Plan& plan);

/// Removes the status and start files of the work's tiles and the merge status of its frames, so
/// that status and merge see them as not run yet; logs are overwritten by the new tasks.
void clearForResume(const Plan& plan, const ResumeWork& work);

} // namespace deepfarm
