#include "resume.h"

#include "farm_status.h"

#include <algorithm>
#include <filesystem>

namespace deepfarm {

namespace fs = std::filesystem;

ResumeWork resumeWork(const Plan& plan) {
    ResumeWork work;
    for (std::size_t fi = 0; fi < plan.frames.size(); ++fi) {
        const Frame& f = plan.frames[fi];
        bool redo = false;
        for (std::size_t ti = 0; ti < f.tiles.size(); ++ti) {
            const TaskStatus s = readStatus(plan.out + "/" + tileStatus(f, f.tiles[ti]));
            if (s.present && s.status == 0) continue;
            work.tiles.emplace_back(fi, ti);
            redo = true;
        }
        const TaskStatus merge = readStatus(plan.out + "/" + mergeStatus(f));
        const bool remerge = redo || !merge.present || merge.status != 0;
        if (remerge) work.frames.push_back(fi);
        const TaskStatus comp = readStatus(plan.out + "/" + compStatus(f));
        if (!plan.comp.empty() && (remerge || !comp.present || comp.status != 0))
            work.comps.push_back(fi);
    }
    return work;
}

std::string describeResume(const Plan& plan, const ResumeWork& work) {
    if (work.empty()) return "resume: nothing to do, every frame is done";
    std::string tiles;
    std::size_t lastFrame = plan.frames.size();
    for (const auto& [fi, ti] : work.tiles) {
        if (fi != lastFrame) {
            tiles += (tiles.empty() ? "frame " : "; frame ") + plan.frames[fi].label + ":";
            lastFrame = fi;
        }
        tiles += " " + plan.frames[fi].tiles[ti].name;
    }
    std::string frames;
    for (std::size_t fi : work.frames)
        frames += (frames.empty() ? "" : ", ") + plan.frames[fi].label;
    const std::size_t n = work.tiles.size(), m = work.frames.size();
    std::string line =
        "resume would render " + std::to_string(n) + " tile" + (n == 1 ? "" : "s") + " again";
    if (n) line += " (" + tiles + ")";
    line += " and merge " + std::to_string(m) + " frame" + (m == 1 ? "" : "s") +
            (m ? " (" + frames + ")" : "");
    if (!plan.comp.empty()) {
        std::string comps;
        for (std::size_t fi : work.comps)
            comps += (comps.empty() ? "" : ", ") + plan.frames[fi].label;
        line += ", then comp " + std::to_string(work.comps.size()) + " (" + comps + ")";
    }
    return line;
}

std::vector<std::string> activeJobs(const Plan& plan) {
    if (plan.mode != "slurm") return {};
    std::vector<std::string> ids;
    auto add = [&](const std::string& id) {
        if (!id.empty() && std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    };
    for (const Frame& f : plan.frames) {
        add(f.arrayJob);
        for (const Tile& t : f.tiles) add(t.arrayJob);
        add(f.mergeJob);
        add(f.compJob);
    }
    const JobStates jobs = queryJobs(ids);
    std::vector<std::string> active;
    for (const auto& [id, state] : jobs.state) {
        const std::string job = id.substr(0, id.find('_'));
        if (!isFinalState(state) && std::find(active.begin(), active.end(), job) == active.end())
            active.push_back(job);
    }
    return active;
}

void clearForResume(const Plan& plan, const ResumeWork& work) {
    std::error_code ec;
    for (const auto& [fi, ti] : work.tiles) {
        const Frame& f = plan.frames[fi];
        fs::remove(plan.out + "/" + tileStatus(f, f.tiles[ti]), ec);
        fs::remove(plan.out + "/" + tileRun(f, f.tiles[ti]), ec); // not taken for a requeue
    }
    for (std::size_t fi : work.frames)
        fs::remove(plan.out + "/" + mergeStatus(plan.frames[fi]), ec);
}

} // namespace deepfarm
