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
    if (in >> s.status >> s.start >> s.end >> s.host) {
        s.present = true;
        if (!(in >> s.restarts)) s.restarts = 0;
    }
    return s;
}

TaskStart readStart(const std::string& file) {
    TaskStart s;
    std::ifstream in(file);
    if (in >> s.start >> s.host >> s.restarts) s.present = true;
    return s;
}

bool isRequeuedState(const std::string& state) {
    return state == "PENDING" || state == "REQUEUED" || state == "REQUEUE_HOLD" ||
           state == "REQUEUE_FED";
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

namespace {

// A frame merged, with --comp: done once its comp wrote status 0.
FrameReport compReport(const Plan& plan, const Frame& f, const JobStates& jobs, FrameReport r) {
    r.final = false; // the merge is over, the comp may not be
    const std::string out = plan.out + "/";
    TaskStatus comp = readStatus(out + compStatus(f));
    std::string state;
    const bool slurm = plan.mode == "slurm" && jobs.known && !f.compJob.empty();
    const std::string task = f.compJob + "_" + std::to_string(f.compIndex);
    if (!comp.present && slurm) {
        state = jobs.of(task);
        comp = readStatus(out + compStatus(f));
    }
    if (comp.present) {
        r.final = true;
        if (comp.status == 0) {
            r.state = FrameState::Done;
            return r;
        }
        r.state = FrameState::Failed;
        const std::string why = lastLine(out + compLog(f));
        r.problems.push_back("comp: " + describeStatus(comp.status) + ": " +
                             (why.empty() ? "no message" : why) + " (log " + out + compLog(f) +
                             ")");
        return r;
    }
    const bool gone = slurm && (isFinalState(state) ||
                                (state.empty() && jobs.of(f.compJob + "_pending").empty()));
    if (gone) {
        r.state = FrameState::Failed;
        r.final = true;
        r.problems.push_back("comp task " + task + " ended " +
                             (state.empty() ? "(no longer known to Slurm)" : state) +
                             " without a status (log " + out + "logs/slurm.comp." + task + ".out)");
        return r;
    }
    r.state = FrameState::Running;
    r.notes.push_back("merged; comp to run");
    return r;
}

} // namespace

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
            if (s.restarts > 0) ++r.tilesRequeued;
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
        // Started before and back in the queue: Slurm requeued it (its node failed, or scontrol
        // requeue); it will run again.
        const TaskStart started = readStart(out + tileRun(f, t));
        if (slurm && started.present && isRequeuedState(state)) {
            ++r.tilesRequeued;
            anyStarted = true;
            r.notes.push_back(where + ": requeued by Slurm (" + state + ", restart " +
                              std::to_string(started.restarts + 1) + "; it had started on " +
                              started.host + ")");
            continue;
        }
        if (slurm && started.present && state == "RUNNING" && started.restarts > 0) {
            ++r.tilesRequeued;
            r.notes.push_back(where + ": running again after " + std::to_string(started.restarts) +
                              " requeue" + (started.restarts > 1 ? "s" : "") + " by Slurm");
        }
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
        if (merge.status == 0 && plan.comp.empty()) {
            r.state = FrameState::Done;
            return r;
        }
        if (merge.status == 0) return compReport(plan, f, jobs, std::move(r));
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
        for (const Frame& f : plan.frames) {
            if (!plan.comp.empty() && !f.compJob.empty() &&
                !readStatus(plan.out + "/" + compStatus(f)).present &&
                std::find(ids.begin(), ids.end(), f.compJob) == ids.end())
                ids.push_back(f.compJob);
            if (!readStatus(plan.out + "/" + mergeStatus(f)).present) {
                for (const Tile& t : f.tiles) {
                    const std::string array = arrayJobOf(f, t);
                    if (std::find(ids.begin(), ids.end(), array) == ids.end()) ids.push_back(array);
                }
                ids.push_back(f.mergeJob);
            }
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
            const std::string requeued =
                r.tilesRequeued ? ", " + std::to_string(r.tilesRequeued) + " requeued" : "";
            std::snprintf(buf, sizeof buf,
                          "done: %s/%s (%d tiles%s, %.2f s a tile, merge %.2f s)\n",
                          plan.out.c_str(), framePath(f).c_str(), tiles, requeued.c_str(),
                          r.renderSeconds / std::max(1, r.tilesDone), r.mergeSeconds);
            text += buf;
        } else if (r.state == FrameState::Failed && r.final) {
            text += "FAILED\n";
        } else if (r.state == FrameState::Pending) {
            text += "pending\n";
        } else {
            text += "running: " + std::to_string(r.tilesDone) + " of " + std::to_string(tiles) +
                    " tiles done" +
                    (r.tilesFailed ? ", " + std::to_string(r.tilesFailed) + " failed" : "") +
                    (r.tilesRequeued ? ", " + std::to_string(r.tilesRequeued) + " requeued" : "") +
                    "\n";
        }
        for (const std::string& p : r.problems) text += "  " + p + "\n";
        if (r.state != FrameState::Done)
            for (const std::string& n : r.notes) text += "  " + n + "\n";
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
            merged +=
                readStatus(plan.out + "/" + (plan.comp.empty() ? mergeStatus(f) : compStatus(f)))
                    .present;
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
