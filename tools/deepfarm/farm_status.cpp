#include "farm_status.h"

#include "cli.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

namespace deepfarm {

TaskStatus readStatus(const std::string& file) {
    TaskStatus s;
    std::ifstream in(file);
    if (in >> s.status >> s.start >> s.end >> s.host) s.present = true;
    return s;
}

std::string lastLine(const std::string& file) {
    std::ifstream in(file);
    std::string line, last;
    while (std::getline(in, line))
        if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
    return last;
}

std::string describeStatus(int status) {
    if (status > 128 && status < 160) return "killed by signal " + std::to_string(status - 128);
    return "status " + std::to_string(status);
}

FrameReport frameReport(const Plan& plan, const Frame& f, const JobStates& jobs) {
    FrameReport r;
    const std::string out = plan.out + "/";
    const bool slurm = plan.mode == "slurm" && jobs.known;
    TaskStatus merge = readStatus(out + mergeStatus(f));
    std::string mergeState;
    if (!merge.present && slurm) {
        mergeState = jobs.of(f.mergeJob);
        // Read again: the job may have written its status just before squeue answered.
        merge = readStatus(out + mergeStatus(f));
    }
    // Over: the merge wrote its status, or Slurm says (or no longer knows) it ended without one.
    const bool over = merge.present || (slurm && (mergeState.empty() || isFinalState(mergeState)));
    bool anyStarted = false;
    for (const Tile& t : f.tiles) {
        const TaskStatus s = readStatus(out + tileStatus(f, t));
        const std::string where = "tile " + t.name + " (crop " + t.crop() + ")";
        const std::string task = taskIdOf(f, t);
        if (s.present && s.status == 0) {
            ++r.tilesDone;
            r.renderSeconds += s.end - s.start;
            anyStarted = true;
            continue;
        }
        if (s.present) {
            ++r.tilesFailed;
            const std::string why = lastLine(out + tileLog(f, t));
            r.problems.push_back(where + ": " + describeStatus(s.status) + ": " +
                                 (why.empty() ? "no message" : why) + " (log " + out +
                                 tileLog(f, t) + ")");
            continue;
        }
        // No status: still to run, or it ended without writing one (cancelled, killed, node lost).
        const std::string state = slurm ? jobs.of(task) : "";
        if (state == "RUNNING") anyStarted = true;
        const bool gone =
            slurm && (isFinalState(state) ||
                      (state.empty() && jobs.of(arrayJobOf(f, t) + "_pending").empty()));
        // Without Slurm's word (a local job, or the merge over), a tile with no status has ended.
        if (gone || (over && !slurm)) {
            ++r.tilesFailed;
            std::string line = where + ": ended without a status (";
            if (!state.empty())
                line += "Slurm: " + state;
            else if (plan.mode == "slurm")
                line += "cancelled, out of time or its node lost?";
            else
                line += "the local run was interrupted?";
            line += "; log " + out + tileLog(f, t);
            if (plan.mode == "slurm") line += ", " + out + "logs/slurm.tiles." + task + ".out";
            r.problems.push_back(line + ")");
        }
    }
    if (!merge.present && over) {
        r.state = FrameState::Failed;
        r.final = true;
        r.problems.push_back("merge job " + f.mergeJob + " ended " +
                             (mergeState.empty() ? "(no longer known to Slurm)" : mergeState) +
                             " without a status (log " + out + "logs/slurm.merge." + f.label + "." +
                             f.mergeJob + ".out)");
        return r;
    }
    if (merge.present) {
        r.final = true;
        r.mergeSeconds = merge.end - merge.start;
        if (merge.status == 0) {
            r.state = FrameState::Done;
            return r;
        }
        r.state = FrameState::Failed;
        if (r.problems.empty()) {
            const std::string why = lastLine(out + mergeLog(f));
            r.problems.push_back("merge: " + describeStatus(merge.status) + ": " +
                                 (why.empty() ? "no message" : why) + " (log " + out + mergeLog(f) +
                                 ")");
        }
        return r;
    }
    r.state = anyStarted || r.tilesFailed ? FrameState::Running : FrameState::Pending;
    return r;
}

FarmReport farmReport(const Plan& plan) {
    JobStates jobs;
    if (plan.mode == "slurm") {
        // Ask squeue only about frames without a merge status.
        std::vector<std::string> ids;
        for (const Frame& f : plan.frames)
            if (!readStatus(plan.out + "/" + mergeStatus(f)).present) {
                for (const Tile& t : f.tiles) {
                    const std::string array = arrayJobOf(f, t);
                    if (std::find(ids.begin(), ids.end(), array) == ids.end()) ids.push_back(array);
                }
                ids.push_back(f.mergeJob);
            }
        jobs = queryJobs(ids);
    }
    FarmReport report;
    for (const Frame& f : plan.frames) {
        FrameReport r = frameReport(plan, f, jobs);
        if (r.final && r.state == FrameState::Done)
            ++report.done;
        else if (r.final)
            ++report.failed;
        else
            ++report.unfinished;
        report.frames.push_back(std::move(r));
    }
    return report;
}

std::string formatReport(const Plan& plan, const FarmReport& report) {
    std::string text;
    char buf[256];
    for (std::size_t i = 0; i < plan.frames.size(); ++i) {
        const Frame& f = plan.frames[i];
        const FrameReport& r = report.frames[i];
        const int tiles = int(f.tiles.size());
        text += "frame " + f.label + ": ";
        if (r.state == FrameState::Done) {
            std::snprintf(buf, sizeof buf, "done: %s/%s (%d tiles, %.2f s a tile, merge %.2f s)\n",
                          plan.out.c_str(), framePath(f).c_str(), tiles,
                          r.renderSeconds / std::max(1, r.tilesDone), r.mergeSeconds);
            text += buf;
        } else if (r.state == FrameState::Failed && r.final) {
            text += "FAILED\n";
        } else if (r.state == FrameState::Pending) {
            text += "pending\n";
        } else {
            text += "running: " + std::to_string(r.tilesDone) + " of " + std::to_string(tiles) +
                    " tiles done" +
                    (r.tilesFailed ? ", " + std::to_string(r.tilesFailed) + " failed" : "") + "\n";
        }
        for (const std::string& p : r.problems) text += "  " + p + "\n";
    }
    text += std::to_string(report.done) + " of " + std::to_string(plan.frames.size()) +
            " frames done, " + std::to_string(report.failed) + " failed, " +
            std::to_string(report.unfinished) + " to finish\n";
    return text;
}

std::string failureLine(const Plan& plan, const FarmReport& report) {
    for (std::size_t i = 0; i < plan.frames.size(); ++i) {
        const FrameReport& r = report.frames[i];
        if (!(r.final && r.state == FrameState::Failed)) continue;
        std::string line = plan.out + ": " + std::to_string(report.failed) + " of " +
                           std::to_string(plan.frames.size()) + " frames failed; frame " +
                           plan.frames[i].label + ": " +
                           (r.problems.empty() ? std::string("failed") : r.problems.front());
        return line;
    }
    return "";
}

FarmReport waitFor(const Plan& plan, bool quiet) {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto nextQuery = start;
    deeptools::Progress progress("deepfarm frames", plan.frames.size(), quiet);
    std::size_t shown = 0;
    for (;;) {
        std::size_t merged = 0;
        for (const Frame& f : plan.frames)
            merged += readStatus(plan.out + "/" + mergeStatus(f)).present;
        if (merged > shown) progress.advance(merged - shown), shown = merged;
        const auto now = Clock::now();
        if (merged == plan.frames.size() || now >= nextQuery) {
            FarmReport report = farmReport(plan);
            if (report.final()) {
                progress.finish();
                return report;
            }
            const double elapsed = std::chrono::duration<double>(now - start).count();
            nextQuery =
                now + std::chrono::milliseconds(int(1000 * std::clamp(elapsed / 10, 2.0, 30.0)));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
}

} // namespace deepfarm
