#include "job_folder.h"

#include "job_scripts.h"
#include "resume.h"
#include "slurm.h"

#include "atomic_output.h"

#include <deep/error.h>

#include <algorithm>
#include <filesystem>

namespace deepfarm {

namespace fs = std::filesystem;

void prepareFolder(const Plan& plan, bool force) {
    const fs::path out(plan.out);
    std::error_code ec;
    if (fs::exists(out / "farm.json", ec)) {
        if (!force)
            throw deep::Error(plan.out +
                              ": already holds a deepfarm job (farm.json); --force replaces it");
        const std::vector<std::string> active = activeJobs(readPlan(plan.out));
        if (!active.empty()) {
            std::string list;
            for (const std::string& id : active) list += (list.empty() ? "" : ", ") + id;
            throw deep::Error(plan.out + ": jobs " + list +
                              " of the previous submission are still queued or running; "
                              "scancel them first");
        }
        for (const char* dir : {"tiles", "logs", "status", "scripts", "resume", "comp"})
            fs::remove_all(out / dir, ec);
        fs::remove(out / "tasks.tsv", ec);
        fs::remove(out / "comp.tsv", ec);
    }
    fs::create_directories(out, ec);
    if (ec) throw deep::Error(plan.out + ": cannot create the folder: " + ec.message());
    for (const Frame& f : plan.frames)
        deeptools::checkOutput((out / framePath(f)).string(), {}, force);
}

void savePlan(const Plan& plan) {
    deeptools::writeAtomically(plan.out + "/farm.json", [&](const std::string& temp) {
        writeFile(temp, planJson(plan), false);
    });
}

} // namespace deepfarm
