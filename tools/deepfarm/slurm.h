// Talking to Slurm through its commands: sbatch to submit the tile arrays and the merge jobs,
// squeue to learn the state of jobs that have not written a status file yet. The argument lists
// and the parsing of what the commands print are functions of their own, so that they can be
// checked without a cluster.
#pragma once

#include "farm_plan.h"
#include "processes.h"

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace deepfarm {

/// Resource requests, the same for every task (a merge takes as much as a tile); farm.json keeps
/// them for `deepfarm resume`.
using SlurmOptions = TaskResources;

/// MaxArraySize from `scontrol show config` output; 1001 (Slurm's default) when it names none.
int parseMaxArraySize(const std::string& config);

/// MaxArraySize of the cluster (the largest array index is one less); 1001 when it cannot be read.
int maxArraySize();

/// The job id a `sbatch --parsable` run printed ("12" of "12;cluster"); a failed run, or output
/// that is not an id, throws deep::Error "sbatch failed (status N): FIRST LINE OF ITS STDERR".
std::string submittedJobId(const Captured& sbatchRun);

/// Runs `sbatch --parsable ARGS...` and returns the new job's id (submittedJobId).
std::string sbatch(const std::vector<std::string>& args);

/// --cpus-per-task, --mem, --time, then --partition and --account when set, then the extra
/// sbatch arguments as given.
std::vector<std::string> resourceArgs(const SlurmOptions& o);

/// One job array: frames [first, last] of the plan, whose tasks are offset .. offset + tasks - 1.
struct TaskArray {
    std::size_t first = 0, last = 0;
    std::size_t tasks = 0;
    int offset = 0;
};

/// The plan's frames grouped into arrays of whole frames, each of at most `maxArraySize` tasks. A
/// frame with more tiles than that throws deep::Error.
std::vector<TaskArray> taskArrays(const Plan& plan, int maxArraySize);

/// sbatch's arguments for an array: --array=0-(tasks-1)[%maxRunning], job name, output, chdir,
/// resources, then `scripts/tile.sh OFFSET`.
std::vector<std::string> arrayArgs(const Plan& plan, const TaskArray& array, const SlurmOptions& o);

/// sbatch's arguments for a frame's merge job, from the frame's arrayJob and arrayOffset:
/// --dependency=afterany on exactly its tiles' array tasks, job name, output, chdir, resources,
/// then `scripts/merge.sh LABEL`.
std::vector<std::string> mergeArgs(const Plan& plan, const Frame& frame, const SlurmOptions& o);

/// The same with --dependency=afterany on exactly `tasks` ("JOB_INDEX" each), none when empty.
std::vector<std::string> mergeArgs(const Plan& plan, const Frame& frame, const SlurmOptions& o,
                                   const std::vector<std::string>& tasks);

/// Submits the plan: the tasks in arrays of whole frames (each at most MaxArraySize tasks), then a
/// merge job per frame that waits for (afterany) exactly its tiles' array tasks. Fills in the job
/// ids. On a failed sbatch the jobs already submitted are cancelled and the error rethrown.
void submit(Plan& plan, const SlurmOptions& o);

/// What `deepfarm resume` submits again: tiles (frame and tile index into the plan) and the
/// frames that get a new merge (every frame of those tiles, and frames whose merge alone failed).
struct ResumeWork {
    std::vector<std::pair<std::size_t, std::size_t>> tiles;
    std::vector<std::size_t> frames;
    std::vector<std::size_t> comps; ///< frames whose comp runs again (with --comp)
    bool empty() const { return tiles.empty() && frames.empty() && comps.empty(); }
};

/// Submits `work` as round `round` of resumption: the tiles' task numbers are written, one a line,
/// to OUT/resume/round.R.tasks; arrays of whole frames (at most `maxArraySize` tasks each) run
/// `tile.sh --list FILE OFFSET`, and each frame gets a merge job depending on (afterany) exactly
/// its resubmitted tiles. Sets the tiles' arrayJob and arrayIndex and the frames' mergeJob. On a
/// failed sbatch the jobs already submitted are cancelled and the error rethrown.
void submitResume(Plan& plan, const ResumeWork& work, const SlurmOptions& o, int round,
                  int maxArraySize);

/// Submits the comp tasks of `frames` (indices into the plan) as arrays of at most `maxArraySize`
/// tasks running `comp.sh --array LIST OFFSET`, each depending (afterany) on the merge jobs of its
/// frames; LIST is comp.tsv when `list` is "" (all frames, in order), else `list`, a file of the
/// frames' labels written here. Sets the frames' compJob and compIndex; on a failed sbatch
/// cancels what it submitted here and rethrows.
void submitComp(Plan& plan, const std::vector<std::size_t>& frames, const SlurmOptions& o,
                int maxArraySize, const std::string& list);

/// Job states from squeue (all states, while the controller remembers the job): "ID" for a job,
/// "ID_T" for a started array task; "ID_[...]" (tasks not started yet) is recorded as ID_pending.
/// `known` is false when squeue could not be run at all.
struct JobStates {
    bool known = false;
    std::map<std::string, std::string> state;
    /// The state of a job or task, "" when squeue did not list it.
    std::string of(const std::string& id) const;
};

/// The states in `squeue -o "%i %T"` output (known is true).
JobStates parseJobStates(const std::string& squeueOutput);

/// Asks squeue about `ids` (jobs or arrays). squeue's "Invalid job id" (it knows none of them, all
/// purged) is an answer: known, no states. Nothing asked, or no squeue, is unknown.
JobStates queryJobs(const std::vector<std::string>& ids);

/// True for the states a job leaves only by being requeued.
bool isFinalState(const std::string& state);

} // namespace deepfarm
