// Talking to Slurm through its commands: sbatch to submit the tile arrays and the merge jobs,
// squeue to learn the state of jobs that have not written a status file yet.
#pragma once

#include "farm_plan.h"
#include "job_scripts.h"
#include "processes.h"

#include <deep/error.h>

#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace deepfarm {

/// Resource requests, the same for every task (a merge takes as much as a tile).
struct SlurmOptions {
    int cpusPerTask = 1;
    std::string memory = "2G", time = "01:00:00", partition, account;
    int maxRunning = 0;                  ///< array throttle (%N), 0 = none
    std::vector<std::string> sbatchArgs; ///< passed to every sbatch as they are
};

/// MaxArraySize of the cluster (the largest array index is one less); 1001 when it cannot be read.
inline int maxArraySize() {
    const Captured c = capture({"scontrol", "show", "config"});
    std::istringstream lines(c.out);
    for (std::string line; std::getline(lines, line);)
        if (line.rfind("MaxArraySize", 0) == 0) {
            const std::size_t eq = line.find('=');
            if (eq != std::string::npos) {
                try {
                    const int n = std::stoi(line.substr(eq + 1));
                    if (n > 1) return n;
                } catch (const std::exception&) {
                }
            }
        }
    return 1001;
}

/// Runs sbatch with `args` and returns the new job's id (what --parsable prints, cluster dropped).
inline std::string sbatch(const std::vector<std::string>& args) {
    std::vector<std::string> command = {"sbatch", "--parsable"};
    command.insert(command.end(), args.begin(), args.end());
    const Captured c = capture(command);
    const std::string id = firstLine(c.out).substr(0, firstLine(c.out).find(';'));
    if (c.status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
        const std::string why = firstLine(c.err).empty() ? firstLine(c.out) : firstLine(c.err);
        throw deep::Error(
            "sbatch failed" +
            (c.status > 0 ? " (status " + std::to_string(c.status) + ")" : std::string()) + ": " +
            (why.empty() ? "no message" : why));
    }
    return id;
}

inline std::vector<std::string> resourceArgs(const SlurmOptions& o) {
    std::vector<std::string> a = {"--cpus-per-task=" + std::to_string(o.cpusPerTask),
                                  "--mem=" + o.memory, "--time=" + o.time};
    if (!o.partition.empty()) a.push_back("--partition=" + o.partition);
    if (!o.account.empty()) a.push_back("--account=" + o.account);
    a.insert(a.end(), o.sbatchArgs.begin(), o.sbatchArgs.end());
    return a;
}

/// Submits the plan: the tasks in arrays of whole frames (each at most MaxArraySize tasks), then a
/// merge job per frame that waits for (afterany) exactly its tiles' array tasks. Fills in the job
/// ids. On a failed sbatch the jobs already submitted are cancelled and the error rethrown.
inline void submit(Plan& plan, const SlurmOptions& o) {
    const int limit = maxArraySize();
    const std::string jobName = "deepfarm." + fs::path(plan.out).filename().string();
    std::vector<std::string> submitted;
    try {
        std::size_t first = 0;
        while (first < plan.frames.size()) {
            // Whole frames into one array while the task count fits.
            std::size_t last = first;
            std::size_t tasks = plan.frames[first].tiles.size();
            if (int(tasks) > limit)
                throw deep::Error("a frame has " + std::to_string(tasks) +
                                  " tiles, more than the cluster's MaxArraySize " +
                                  std::to_string(limit) + ": use a coarser --tiles grid");
            while (last + 1 < plan.frames.size() &&
                   int(tasks + plan.frames[last + 1].tiles.size()) <= limit)
                tasks += plan.frames[++last].tiles.size();
            const int offset = plan.frames[first].tiles.front().task;
            std::string array = "--array=0-" + std::to_string(tasks - 1);
            if (o.maxRunning > 0) array += "%" + std::to_string(o.maxRunning);
            std::vector<std::string> args = {array, "--job-name=" + jobName + ".tiles",
                                             "--output=" + plan.out + "/logs/slurm.tiles.%A_%a.out",
                                             "--chdir=" + plan.out};
            const std::vector<std::string> resources = resourceArgs(o);
            args.insert(args.end(), resources.begin(), resources.end());
            args.push_back(plan.out + "/scripts/tile.sh");
            args.push_back(std::to_string(offset));
            const std::string arrayJob = sbatch(args);
            submitted.push_back(arrayJob);

            for (std::size_t i = first; i <= last; ++i) {
                Frame& f = plan.frames[i];
                f.arrayJob = arrayJob;
                f.arrayOffset = offset;
                std::string dependency = "--dependency=afterany";
                for (const Tile& t : f.tiles)
                    dependency += ":" + arrayJob + "_" + std::to_string(t.task - offset);
                std::vector<std::string> merge = {
                    dependency, "--job-name=" + jobName + ".merge." + f.label,
                    "--output=" + plan.out + "/logs/slurm.merge." + f.label + ".%j.out",
                    "--chdir=" + plan.out};
                merge.insert(merge.end(), resources.begin(), resources.end());
                merge.push_back(plan.out + "/scripts/merge.sh");
                merge.push_back(f.label);
                f.mergeJob = sbatch(merge);
                submitted.push_back(f.mergeJob);
            }
            first = last + 1;
        }
    } catch (...) {
        if (!submitted.empty()) {
            std::vector<std::string> cancel = {"scancel"};
            cancel.insert(cancel.end(), submitted.begin(), submitted.end());
            capture(cancel);
        }
        throw;
    }
}

/// Job states from squeue (all states, while the controller remembers the job): "ID" for a job,
/// "ID_T" for a started array task; "ID_[...]" (tasks not started yet) is recorded as ID_pending.
/// `known` is false when squeue could not be run at all.
struct JobStates {
    bool known = false;
    std::map<std::string, std::string> state;
    std::string of(const std::string& id) const {
        const auto it = state.find(id);
        return it == state.end() ? "" : it->second;
    }
};

inline JobStates queryJobs(const std::vector<std::string>& ids) {
    JobStates s;
    if (ids.empty()) return s;
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
    const Captured c = capture({"squeue", "-h", "-t", "all", "-j", list, "-o", "%i %T"});
    if (c.status < 0) return s; // no squeue here
    // squeue exits 1 with "Invalid job id" when it knows none of them: all have been purged.
    if (c.status != 0 && c.err.find("Invalid job id") == std::string::npos) return s;
    s.known = true;
    std::istringstream lines(c.out);
    std::string id, state;
    while (lines >> id >> state) {
        const std::size_t bracket = id.find("_[");
        if (bracket != std::string::npos)
            s.state[id.substr(0, bracket) + "_pending"] = state;
        else
            s.state[id] = state;
    }
    return s;
}

/// True for the states a job leaves only by being requeued.
inline bool isFinalState(const std::string& state) {
    return state == "COMPLETED" || state == "FAILED" || state == "CANCELLED" ||
           state == "TIMEOUT" || state == "NODE_FAIL" || state == "OUT_OF_MEMORY" ||
           state == "PREEMPTED" || state == "BOOT_FAIL" || state == "DEADLINE" ||
           state == "SPECIAL_EXIT";
}

} // namespace deepfarm
