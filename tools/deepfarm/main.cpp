// deepfarm: render frames as tiles on a Slurm cluster (or on this machine with --local) and merge
// each frame's tiles into one deep EXR, identical byte for byte to a one-machine render. This file
// is the command line; the job's plan, scripts, submission and status are deepfarm_core's.
#include "comp_spec.h"
#include "farm_plan.h"
#include "farm_status.h"
#include "job_folder.h"
#include "job_scripts.h"
#include "local_runner.h"
#include "resume.h"
#include "slurm.h"

#include "cli.h"

#include <deep/error.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace {

using namespace deepfarm;
namespace fs = std::filesystem;

struct Options {
    PlanRequest request;
    std::string renderArgs, binDir, statusDir, comp;
    Pipeline pipe;
    SlurmOptions slurm;
    bool wait = false;
    deeptools::CommonOptions common;
};

// The folder this program is in: deeprender and the exrdeep tools are installed beside it.
std::string ownFolder() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string(".") : self.parent_path().string();
}

std::vector<std::string> splitWords(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> words;
    for (std::string w; in >> w;) words.push_back(w);
    return words;
}

// Prints the report and turns a failed frame into the one-line error.
int finishWith(const Plan& plan, const FarmReport& report) {
    std::fputs(formatReport(plan, report).c_str(), stdout);
    std::fflush(stdout);
    if (report.failed) throw deep::Error(failureLine(plan, report));
    return report.exitStatus();
}

// "1, 2, 3", or "1 ... 9" when long.
std::string idList(const std::vector<std::string>& ids) {
    if (ids.size() > 4) return ids.front() + " ... " + ids.back();
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ", ") + id;
    return list;
}

// --local: tasks at once, each with cpusPerTask threads, over --threads cores (default all).
int localSlots(const Options& o, int cpusPerTask) {
    const int cores = o.common.threads > 0 ? o.common.threads
                                           : int(std::max(1u, std::thread::hardware_concurrency()));
    return std::max(1, cores / cpusPerTask);
}

int submitCommand(Options& o) {
    o.pipe.binDir = o.binDir.empty() ? ownFolder() : absoluteFolder(o.binDir);
    o.pipe.renderArgs = splitWords(o.renderArgs);
    if (!o.request.resolution.empty()) {
        int w = 0, h = 0;
        parseResolution(o.request.resolution, w, h);
        o.pipe.renderArgs.insert(o.pipe.renderArgs.begin(), {"--resolution", o.request.resolution});
    }
    checkRenderArgs(splitWords(o.renderArgs));
    checkTools(o.pipe);
    CompSpec spec;
    if (!o.comp.empty()) {
        spec = readCompSpec(o.comp);
        for (const std::string& tool : compTools(spec))
            if (::access((o.pipe.binDir + "/" + tool).c_str(), X_OK) != 0)
                throw deep::Error(
                    o.pipe.binDir + "/" + tool +
                    ": not found (--bin-dir names the folder of the toolkit's tools)");
    }
    Plan plan = makePlan(o.request);
    plan.resources = o.slurm;
    plan.comp = spec.file;
    if (!o.request.local) {
        const Captured probe = capture({"sbatch", "--version"});
        if (probe.status != 0)
            throw deep::Error("sbatch: cannot run it (is Slurm installed here? --local runs the "
                              "same job without it)");
    }
    prepareFolder(plan, o.common.force);
    writeJobFiles(plan, o.pipe);
    if (!plan.comp.empty()) {
        writeFile(plan.out + "/comp.tsv", compTable(plan, spec), false);
        writeFile(plan.out + "/scripts/comp.sh", compScript(plan, spec, o.pipe.binDir), true);
    }
    savePlan(plan);
    std::size_t tasks = 0;
    for (const Frame& f : plan.frames) tasks += f.tiles.size();

    if (o.request.local) {
        runLocally(plan, localSlots(o, o.slurm.cpusPerTask), o.slurm.cpusPerTask, o.common.quiet);
        return finishWith(plan, farmReport(plan));
    }
    try {
        submit(plan, o.slurm);
    } catch (...) {
        // Nothing is queued (submit cancelled what it had submitted): the folder holds no job.
        std::error_code ec;
        fs::remove(fs::path(plan.out) / "farm.json", ec);
        throw;
    }
    savePlan(plan);
    if (!o.common.quiet) {
        std::vector<std::string> arrays, merges;
        for (const Frame& f : plan.frames) {
            if (arrays.empty() || arrays.back() != f.arrayJob) arrays.push_back(f.arrayJob);
            merges.push_back(f.mergeJob);
        }
        std::fprintf(stderr,
                     "deepfarm: submitted %zu tile tasks (array%s %s) and %zu merge jobs (%s); "
                     "deepfarm status %s reports on them\n",
                     tasks, arrays.size() > 1 ? "s" : "", idList(arrays).c_str(), merges.size(),
                     idList(merges).c_str(), plan.out.c_str());
    }
    if (!o.wait) return 0;
    return finishWith(plan, waitFor(plan, o.common.quiet));
}

int statusCommand(const Options& o) {
    const Plan plan = readPlan(o.statusDir);
    const FarmReport report = o.wait ? waitFor(plan, true) : farmReport(plan);
    // What resume would do, once nothing is left to run.
    if (report.final() && report.failed) {
        std::fputs(formatReport(plan, report).c_str(), stdout);
        std::puts(describeResume(plan, resumeWork(plan)).c_str());
        std::fflush(stdout);
        throw deep::Error(failureLine(plan, report));
    }
    return finishWith(plan, report);
}

int resumeCommand(const Options& o) {
    Plan plan = readPlan(o.statusDir);
    const std::vector<std::string> active = activeJobs(plan);
    if (!active.empty()) {
        std::string list;
        for (const std::string& id : active) list += (list.empty() ? "" : ", ") + id;
        throw deep::Error(plan.out + ": jobs " + list +
                          " are still queued or running; resume once they have ended (deepfarm "
                          "status --wait) or scancel them");
    }
    const ResumeWork work = resumeWork(plan);
    if (!o.common.quiet) std::fprintf(stderr, "deepfarm: %s\n", describeResume(plan, work).c_str());
    if (work.empty()) return finishWith(plan, farmReport(plan));
    clearForResume(plan, work);
    if (plan.mode == "local") {
        runLocally(plan, work, localSlots(o, plan.resources.cpusPerTask),
                   plan.resources.cpusPerTask, o.common.quiet);
        return finishWith(plan, farmReport(plan));
    }
    submitResume(plan, work, plan.resources, plan.resumes + 1, maxArraySize());
    ++plan.resumes;
    savePlan(plan);
    if (!o.wait) return 0;
    return finishWith(plan, waitFor(plan, o.common.quiet));
}

} // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"Render frames as tiles on a Slurm cluster, or on this machine with --local, and\n"
                 "merge each frame's tiles into one deep EXR (byte for byte the whole frame's "
                 "render).\n"
                 "Outputs: OUT/frame.NNNN.exr, tiles in OUT/tiles/, each task's stderr in "
                 "OUT/logs/.",
                 "deepfarm"};
    deeptools::setUpApp(app, "deepfarm submit shot.%04d.json --frames 1-24 --tiles 4x2 -o "
                             "/shared/out/shot --partition render --wait");
    app.require_subcommand(1, 1);

    CLI::App* sub =
        app.add_subcommand("submit", "Render a frame range as tiles and merge each frame");
    sub->footer(
        "Example:\n  deepfarm submit shot.%04d.json --frames 1-2 --tiles 2x2 -o out --local\n"
        "  deepfarm submit a.json b.json -o /shared/out --cpus-per-task 8 --mem 16G --wait");
    sub->add_option(
           "scenes", o.request.scenes,
           "Scene files, one a frame, or one printf pattern (shot.%04d.json) with --frames")
        ->required();
    sub->add_option("-o,--output", o.request.out,
                    "Output folder (on a filesystem every node shares)")
        ->required();
    sub->add_option("--frames", o.request.frames,
                    "FIRST-LAST: the pattern's frames, or the list's numbers (default 1-N)");
    sub->add_option("--tiles", o.request.tiles,
                    "Tile grid COLUMNSxROWS: one task a tile a frame (default 2x2)");
    sub->add_option("--resolution", o.request.resolution,
                    "WIDTHxHEIGHT for every frame (default: each scene's)");
    sub->add_option("--render-args", o.renderArgs,
                    "More deeprender options, e.g. \"--mode reyes --samples 16\"");
    sub->add_option(
           "--collapse", o.pipe.collapse,
           "Also collapse each frame (exrdeepcollapse --preset) to frame.NNNN.collapsed.exr")
        ->check(CLI::IsMember({"exact", "recommended"}));
    sub->add_option("--flatten", o.pipe.flatten,
                    "Also flatten each frame to frame.NNNN.EXT (png, exr, tif, jpg)")
        ->check(CLI::IsMember({"png", "exr", "tif", "jpg"}));
    sub->add_option(
        "--comp", o.comp,
        "JSON comp spec: steps (holdout, merge, collapse, defocus, flatten, python) run on "
        "each frame after its merge, one task a frame (docs/farm.md, \"Comp\")");
    sub->add_option("--cpus-per-task", o.slurm.cpusPerTask,
                    "CPUs (render threads) a task (default 1)")
        ->check(CLI::Range(1, 4096));
    sub->add_option("--mem", o.slurm.memory, "Memory a task, as sbatch --mem (default 2G)");
    sub->add_option("--time", o.slurm.time,
                    "Time limit a task, as sbatch --time (default 01:00:00)");
    sub->add_option("--partition", o.slurm.partition, "Slurm partition (default: the cluster's)");
    sub->add_option("--account", o.slurm.account, "Slurm account to charge");
    sub->add_option("--max-running", o.slurm.maxRunning, "At most N tile tasks of an array at once")
        ->check(CLI::Range(0, 1000000));
    sub->add_option("--sbatch-arg", o.slurm.sbatchArgs,
                    "Another sbatch option for every job (repeatable)")
        ->allow_extra_args(false);
    sub->add_option("--bin-dir", o.binDir,
                    "Folder of deeprender and exrdeepmerge on the nodes (default: deepfarm's)");
    sub->add_flag("--local", o.request.local,
                  "Run here without Slurm: tiles in parallel on this machine's cores");
    sub->add_flag("--wait", o.wait,
                  "Wait for the Slurm jobs and report (exit 1 if a frame failed)");
    deeptools::addCommonOptions(*sub, o.common, true, true);

    CLI::App* status = app.add_subcommand(
        "status", "Report on a farm job: frames done, failed (which tile, why), running");
    status->footer("Example:\n  deepfarm status /shared/out/shot\n"
                   "Exit status: 0 all frames done, 1 a frame failed, 3 some still to finish.");
    status->add_option("folder", o.statusDir, "The job's output folder")->required();
    status->add_flag("--wait", o.wait, "Wait until every frame is done or failed");

    CLI::App* resume = app.add_subcommand(
        "resume", "Render again only the tiles that failed or never ended, and merge their frames");
    resume->footer("Example:\n  deepfarm resume /shared/out/shot --wait\n"
                   "Tiles with status 0 are kept as they are; the scenes are read again, so a "
                   "scene fixed since the failure is rendered as it is now. Same resources as the "
                   "submission.");
    resume->add_option("folder", o.statusDir, "The job's output folder")->required();
    resume->add_flag("--wait", o.wait, "Wait for the resubmitted jobs and report (local: always)");
    deeptools::addCommonOptions(*resume, o.common, false, true);

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        if (sub->parsed()) return submitCommand(o);
        if (resume->parsed()) return resumeCommand(o);
        return statusCommand(o);
    });
}
