// Where a farm job stands, from the status files its scripts write (and, for a Slurm job, from
// squeue for the jobs that have not written one): each frame done, failed (naming each failed tile
// and why: the last line of its log), running or pending.
#pragma once

#include "farm_plan.h"
#include "slurm.h"

#include <string>
#include <vector>

namespace deepfarm {

/// A status file: "STATUS START END HOST [RESTARTS]" (RESTARTS: Slurm's requeues of the task).
struct TaskStatus {
    bool present = false;
    int status = 0;
    double start = 0, end = 0;
    std::string host;
    int restarts = 0;
};

/// The status file `file`; not present when it is missing or incomplete.
TaskStatus readStatus(const std::string& file);

/// A tile's start record, status/NAME.run: "START HOST RESTARTS JOB".
struct TaskStart {
    bool present = false;
    double start = 0;
    std::string host;
    int restarts = 0;
};
TaskStart readStart(const std::string& file);

/// True for the states of a task Slurm has put back in the queue (a requeued task is PENDING
/// again, or REQUEUED, REQUEUE_HOLD, REQUEUE_FED on its way there).
bool isRequeuedState(const std::string& state);

/// The last line of a log that is not blank ("" when there is none).
std::string lastLine(const std::string& file);

/// "status N", or "killed by signal N" for the shell's 128 + N.
std::string describeStatus(int status);

enum class FrameState { Done, Failed, Running, Pending };

struct FrameReport {
    FrameState state = FrameState::Pending;
    bool final = false; ///< will not change any more (done, or failed with its merge over)
    int tilesDone = 0, tilesFailed = 0;
    int tilesRequeued = 0; ///< tiles Slurm requeued (done after a requeue, or waiting to rerun)
    double renderSeconds = 0, mergeSeconds = 0; ///< sum over the done tiles; the merge job
    std::vector<std::string> problems;          ///< one line each, naming the tile or the merge
    std::vector<std::string> notes;             ///< requeued tiles: not failures, one line each
};

/// The report of one frame. `jobs` holds squeue's answer for a Slurm job (unknown otherwise). A
/// tile without a status has failed when Slurm says it ended (or no longer knows it or its
/// array's pending tasks), or, without Slurm's word, when the frame's merge is over.
FrameReport frameReport(const Plan& plan, const Frame& f, const JobStates& jobs);

struct FarmReport {
    std::vector<FrameReport> frames;
    int done = 0, failed = 0, unfinished = 0;
    bool final() const { return unfinished == 0; }
    /// 0 all frames done, 1 a frame failed, 3 some still to finish.
    int exitStatus() const { return failed ? 1 : unfinished ? 3 : 0; }
};

/// The report of every frame; a Slurm job asks squeue about the frames without a merge status.
FarmReport farmReport(const Plan& plan);

/// The report as text: a line a frame, then a line for each problem, then a summary line.
std::string formatReport(const Plan& plan, const FarmReport& report);

/// One line for the error path: the first problem of the first failed frame, and how many failed;
/// "" when none failed.
std::string failureLine(const Plan& plan, const FarmReport& report);

/// Polls until every frame is final and returns the report: status files twice a second, squeue
/// (which a busy cluster should not be asked too often) every 2 s at first and every 30 s at most.
/// A progress bar of merged frames unless `quiet`.
FarmReport waitFor(const Plan& plan, bool quiet);

} // namespace deepfarm
