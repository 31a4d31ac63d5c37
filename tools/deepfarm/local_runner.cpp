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
    struct Job {
        std::vector<std::string> args;
        std::string log;
        std::size_t frame;
        bool merge;
    };
    std::deque<Job> ready;
    std::vector<int> tilesLeft;
    const std::string threads = std::to_string(threadsPerTask);
    for (std::size_t i = 0; i < plan.frames.size(); ++i) {
        const Frame& f = plan.frames[i];
        tilesLeft.push_back(int(f.tiles.size()));
        for (const Tile& t : f.tiles)
            ready.push_back({{plan.out + "/scripts/tile.sh", std::to_string(t.task), threads},
                             plan.out + "/logs/local.tile." + std::to_string(t.task) + ".out",
                             i,
                             false});
    }
    std::size_t total = ready.size() + plan.frames.size();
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
        if (!job.merge && --tilesLeft[job.frame] == 0) {
            // A frame's merge goes first in the queue: it finishes the frame sooner.
            const Frame& f = plan.frames[job.frame];
            ready.push_front({{plan.out + "/scripts/merge.sh", f.label, threads},
                              plan.out + "/logs/local.merge." + f.label + ".out",
                              job.frame,
                              true});
        }
    }
    progress.finish();
}

} // namespace deepfarm
