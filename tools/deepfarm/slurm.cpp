#include "slurm.h"

#include "job_scripts.h"

#include <deep/error.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

namespace deepfarm {

namespace fs = std::filesystem;

int parseMaxArraySize(const std::string& config) {
    std::istringstream lines(config);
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

int maxArraySize() {
    return parseMaxArraySize(capture({"scontrol", "show", "config"}).out);
}

std::string submittedJobId(const Captured& c) {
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

std::string sbatch(const std::vector<std::string>& args) {
    std::vector<std::string> command = {"sbatch", "--parsable"};
    command.insert(command.end(), args.begin(), args.end());
    return submittedJobId(capture(command));
}

std::vector<std::string> resourceArgs(const SlurmOptions& o) {
    std::vector<std::string> a = {"--cpus-per-task=" + std::to_string(o.cpusPerTask),
                                  "--mem=" + o.memory, "--time=" + o.time};
    if (!o.partition.empty()) a.push_back("--partition=" + o.partition);
    if (!o.account.empty()) a.push_back("--account=" + o.account);
    a.insert(a.end(), o.sbatchArgs.begin(), o.sbatchArgs.end());
    return a;
}

std::vector<TaskArray> taskArrays(const Plan& plan, int limit) {
    std::vector<TaskArray> arrays;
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
        arrays.push_back({first, last, tasks, plan.frames[first].tiles.front().task});
        first = last + 1;
    }
    return arrays;
}

namespace {

void cancelAll(const std::vector<std::string>& jobs) {
    if (jobs.empty()) return;
    std::vector<std::string> cancel = {"scancel"};
    cancel.insert(cancel.end(), jobs.begin(), jobs.end());
    capture(cancel);
}

std::string jobName(const Plan& plan) {
    return "deepfarm." + fs::path(plan.out).filename().string();
}

} // namespace

std::vector<std::string> arrayArgs(const Plan& plan, const TaskArray& a, const SlurmOptions& o) {
    std::string array = "--array=0-" + std::to_string(a.tasks - 1);
    if (o.maxRunning > 0) array += "%" + std::to_string(o.maxRunning);
    std::vector<std::string> args = {array, "--job-name=" + jobName(plan) + ".tiles", "--requeue",
                                     "--output=" + plan.out + "/logs/slurm.tiles.%A_%a.out",
                                     "--chdir=" + plan.out};
    const std::vector<std::string> resources = resourceArgs(o);
    args.insert(args.end(), resources.begin(), resources.end());
    args.push_back(plan.out + "/scripts/tile.sh");
    args.push_back(std::to_string(a.offset));
    return args;
}

std::vector<std::string> mergeArgs(const Plan& plan, const Frame& f, const SlurmOptions& o) {
    std::vector<std::string> tasks;
    for (const Tile& t : f.tiles) tasks.push_back(taskIdOf(f, t));
    return mergeArgs(plan, f, o, tasks);
}

std::vector<std::string> mergeArgs(const Plan& plan, const Frame& f, const SlurmOptions& o,
                                   const std::vector<std::string>& tasks) {
    std::vector<std::string> args;
    if (!tasks.empty()) {
        std::string dependency = "--dependency=afterany";
        for (const std::string& t : tasks) dependency += ":" + t;
        args.push_back(dependency);
    }
    for (const std::string& a :
         {"--job-name=" + jobName(plan) + ".merge." + f.label, std::string("--requeue"),
          "--output=" + plan.out + "/logs/slurm.merge." + f.label + ".%j.out",
          "--chdir=" + plan.out})
        args.push_back(a);
    const std::vector<std::string> resources = resourceArgs(o);
    args.insert(args.end(), resources.begin(), resources.end());
    args.push_back(plan.out + "/scripts/merge.sh");
    args.push_back(f.label);
    return args;
}

void submit(Plan& plan, const SlurmOptions& o) {
    const int limit = maxArraySize();
    std::vector<std::string> submitted;
    try {
        for (const TaskArray& a : taskArrays(plan, limit)) {
            const std::string arrayJob = sbatch(arrayArgs(plan, a, o));
            submitted.push_back(arrayJob);
            for (std::size_t i = a.first; i <= a.last; ++i) {
                Frame& f = plan.frames[i];
                f.arrayJob = arrayJob;
                f.arrayOffset = a.offset;
                f.mergeJob = sbatch(mergeArgs(plan, f, o));
                submitted.push_back(f.mergeJob);
            }
        }
        if (!plan.comp.empty()) {
            std::vector<std::size_t> all;
            for (std::size_t i = 0; i < plan.frames.size(); ++i) all.push_back(i);
            submitComp(plan, all, o, limit, "");
        }
    } catch (...) {
        cancelAll(submitted);
        throw;
    }
}

void submitResume(Plan& plan, const ResumeWork& work, const SlurmOptions& o, int round, int limit) {
    const std::string list = plan.out + "/resume/round." + std::to_string(round) + ".tasks";
    std::string text;
    for (const auto& [fi, ti] : work.tiles)
        text += std::to_string(plan.frames[fi].tiles[ti].task) + "\n";
    std::error_code ec;
    std::filesystem::create_directories(plan.out + "/resume", ec);
    writeFile(list, text, false);

    // Arrays of whole frames over the list, as taskArrays does over tasks.tsv.
    std::vector<std::string> submitted;
    try {
        std::size_t at = 0;
        while (at < work.tiles.size()) {
            std::size_t end = at;
            while (end < work.tiles.size() && work.tiles[end].first == work.tiles[at].first) ++end;
            if (int(end - at) > limit)
                throw deep::Error("a frame has " + std::to_string(end - at) +
                                  " tiles, more than the cluster's MaxArraySize " +
                                  std::to_string(limit));
            for (;;) {
                std::size_t next = end;
                while (next < work.tiles.size() && work.tiles[next].first == work.tiles[end].first)
                    ++next;
                if (next == end || int(next - at) > limit) break;
                end = next;
            }
            std::string array = "--array=0-" + std::to_string(end - at - 1);
            if (o.maxRunning > 0) array += "%" + std::to_string(o.maxRunning);
            std::vector<std::string> args = {
                array, "--job-name=" + jobName(plan) + ".tiles", "--requeue",
                "--output=" + plan.out + "/logs/slurm.tiles.%A_%a.out", "--chdir=" + plan.out};
            const std::vector<std::string> resources = resourceArgs(o);
            args.insert(args.end(), resources.begin(), resources.end());
            for (const std::string& a :
                 {plan.out + "/scripts/tile.sh", std::string("--list"), list, std::to_string(at)})
                args.push_back(a);
            const std::string job = sbatch(args);
            submitted.push_back(job);
            for (std::size_t i = at; i < end; ++i) {
                Tile& t = plan.frames[work.tiles[i].first].tiles[work.tiles[i].second];
                t.arrayJob = job;
                t.arrayIndex = int(i - at);
            }
            at = end;
        }
        for (std::size_t fi : work.frames) {
            Frame& f = plan.frames[fi];
            std::vector<std::string> tasks;
            for (const auto& [tf, ti] : work.tiles)
                if (tf == fi) tasks.push_back(taskIdOf(f, f.tiles[ti]));
            f.mergeJob = sbatch(mergeArgs(plan, f, o, tasks));
            submitted.push_back(f.mergeJob);
        }
        // Frames whose comp alone runs again keep their old (finished) merge job id: no
        // dependency on it is needed, and Slurm may have forgotten it.
        for (std::size_t fi : work.comps)
            if (std::find(work.frames.begin(), work.frames.end(), fi) == work.frames.end())
                plan.frames[fi].mergeJob.clear();
        submitComp(plan, work.comps, o, limit,
                   plan.out + "/resume/round." + std::to_string(round) + ".comp");
    } catch (...) {
        cancelAll(submitted);
        throw;
    }
}

void submitComp(Plan& plan, const std::vector<std::size_t>& frames, const SlurmOptions& o,
                int limit, const std::string& listFile) {
    if (frames.empty()) return;
    std::string list = plan.out + "/comp.tsv";
    if (!listFile.empty()) {
        std::string text;
        for (std::size_t fi : frames) text += plan.frames[fi].label + "\n";
        writeFile(listFile, text, false);
        list = listFile;
    }
    std::vector<std::string> submitted;
    try {
        for (std::size_t at = 0; at < frames.size(); at += std::size_t(limit)) {
            const std::size_t end = std::min(frames.size(), at + std::size_t(limit));
            std::string array = "--array=0-" + std::to_string(end - at - 1);
            if (o.maxRunning > 0) array += "%" + std::to_string(o.maxRunning);
            std::vector<std::string> args = {array};
            std::string dependency;
            for (std::size_t i = at; i < end; ++i)
                if (!plan.frames[frames[i]].mergeJob.empty())
                    dependency += ":" + plan.frames[frames[i]].mergeJob;
            if (!dependency.empty()) args.push_back("--dependency=afterany" + dependency);
            for (const std::string& a :
                 {"--job-name=" + jobName(plan) + ".comp", std::string("--requeue"),
                  "--output=" + plan.out + "/logs/slurm.comp.%A_%a.out", "--chdir=" + plan.out})
                args.push_back(a);
            const std::vector<std::string> resources = resourceArgs(o);
            args.insert(args.end(), resources.begin(), resources.end());
            for (const std::string& a :
                 {plan.out + "/scripts/comp.sh", std::string("--array"), list, std::to_string(at)})
                args.push_back(a);
            const std::string job = sbatch(args);
            submitted.push_back(job);
            for (std::size_t i = at; i < end; ++i) {
                plan.frames[frames[i]].compJob = job;
                plan.frames[frames[i]].compIndex = int(i - at);
            }
        }
    } catch (...) {
        cancelAll(submitted);
        throw;
    }
}

std::string JobStates::of(const std::string& id) const {
    const auto it = state.find(id);
    return it == state.end() ? "" : it->second;
}

JobStates parseJobStates(const std::string& squeueOutput) {
    JobStates s;
    s.known = true;
    std::istringstream lines(squeueOutput);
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

JobStates queryJobs(const std::vector<std::string>& ids) {
    if (ids.empty()) return {};
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
    const Captured c = capture({"squeue", "-h", "-t", "all", "-j", list, "-o", "%i %T"});
    if (c.status < 0) return {}; // no squeue here
    // squeue exits 1 with "Invalid job id" when it knows none of them: all have been purged.
    if (c.status != 0 && c.err.find("Invalid job id") == std::string::npos) return {};
    return parseJobStates(c.out);
}

bool isFinalState(const std::string& state) {
    return state == "COMPLETED" || state == "FAILED" || state == "CANCELLED" ||
           state == "TIMEOUT" || state == "NODE_FAIL" || state == "OUT_OF_MEMORY" ||
           state == "PREEMPTED" || state == "BOOT_FAIL" || state == "DEADLINE" ||
           state == "SPECIAL_EXIT";
}

} // namespace deepfarm
