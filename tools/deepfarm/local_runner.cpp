#include "local_runner.h"

#include "processes.h"

#include "cli.h"

#include <deep/error.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace deepfarm {

void runLocally(const Plan& plan, int slots, int threadsPerTask, bool quiet) {
    ResumeWork all;
    for (std::size_t fi = 0; fi < plan.frames.size(); ++fi) {
        for (std::size_t ti = 0; ti < plan.frames[fi].tiles.size(); ++ti)
            all.tiles.emplace_back(fi, ti);
        all.frames.push_back(fi);
        if (!plan.comp.empty()) all.comps.push_back(fi);
    }
    runLocally(plan, all, slots, threadsPerTask, quiet);
}

void runLocally(const Plan& plan, const ResumeWork& work, int slots, int threadsPerTask,
                bool quiet) {
    enum Kind { TileJob, MergeJob, CompJob };
    struct Job {
        std::vector<std::string> args;
        std::string log;
        std::size_t frame;
        Kind kind;
    };
    std::deque<Job> ready;
    std::vector<int> tilesLeft(plan.frames.size(), 0);
    const std::string threads = std::to_string(threadsPerTask);
    auto mergeJob = [&](std::size_t fi) {
        const Frame& f = plan.frames[fi];
        return Job{{plan.out + "/scripts/merge.sh", f.label, threads},
                   plan.out + "/logs/local.merge." + f.label + ".out",
                   fi,
                   MergeJob};
    };
    auto compJob = [&](std::size_t fi) {
        const Frame& f = plan.frames[fi];
        return Job{{plan.out + "/scripts/comp.sh", f.label, threads},
                   plan.out + "/logs/local.comp." + f.label + ".out",
                   fi,
                   CompJob};
    };
    std::vector<bool> merges(plan.frames.size(), false), comps(plan.frames.size(), false);
    for (std::size_t fi : work.frames) merges[fi] = true;
    for (std::size_t fi : work.comps) comps[fi] = true;
    for (const auto& [fi, ti] : work.tiles) {
        const Tile& t = plan.frames[fi].tiles[ti];
        ++tilesLeft[fi];
        ready.push_back({{plan.out + "/scripts/tile.sh", std::to_string(t.task), threads},
                         plan.out + "/logs/local.tile." + std::to_string(t.task) + ".out",
                         fi,
                         TileJob});
    }
    // Frames with nothing to render merge (or comp) first.
    for (auto it = work.frames.rbegin(); it != work.frames.rend(); ++it)
        if (tilesLeft[*it] == 0) ready.push_front(mergeJob(*it));
    for (auto it = work.comps.rbegin(); it != work.comps.rend(); ++it)
        if (tilesLeft[*it] == 0 && !merges[*it]) ready.push_front(compJob(*it));
    const std::size_t total = work.tiles.size() + work.frames.size() + work.comps.size();
    deeptools::Progress progress("deepfarm", total, quiet);
    std::map<pid_t, Job> running;
    auto startNext = [&] {
        Job job = std::move(ready.front());
        ready.pop_front();
        const pid_t pid = startLogged(job.args, job.log);
        running.emplace(pid, std::move(job));
    };
    while (!ready.empty() || !running.empty()) {
        while (!ready.empty() && int(running.size()) < slots) startNext();
        int wstatus = 0;
        const pid_t pid = ::waitpid(-1, &wstatus, 0);
        if (pid < 0) {
            if (errno == EINTR) continue;
            throw deep::Error(std::string("waitpid: ") + std::strerror(errno));
        }
        const auto it = running.find(pid);
        if (it == running.end()) continue;
        const Job job = std::move(it->second);
        running.erase(it);
        progress.advance();
        // A frame's merge goes first in the queue: it finishes the frame sooner.
        if (job.kind == TileJob && --tilesLeft[job.frame] == 0 && merges[job.frame])
            ready.push_front(mergeJob(job.frame));
        else if (job.kind == MergeJob && comps[job.frame])
            ready.push_front(compJob(job.frame));
    }
    progress.finish();
}

} // namespace deepfarm
