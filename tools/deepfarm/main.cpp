// deepfarm: render frames as tiles on a Slurm cluster (or on this machine with --local) and merge
// each frame's tiles into one deep EXR, identical byte for byte to a one-machine render.
#include "farm_plan.h"
#include "farm_status.h"
#include "job_scripts.h"
#include "local_runner.h"
#include "slurm.h"

#include "atomic_output.h"
#include "cli.h"

#include <deep/error.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace {

using namespace deepfarm;

struct Options {
    std::vector<std::string> scenes;
    std::string out, frames, tiles = "2x2", resolution, renderArgs, binDir, statusDir;
    Pipeline pipe;
    SlurmOptions slurm;
    bool local = false, wait = false;
    deeptools::CommonOptions common;
};

std::string absoluteFolder(const std::string& path) {
    std::string s = fs::absolute(path).lexically_normal().string();
    while (s.size() > 1 && s.back() == '/') s.pop_back();
    return s;
}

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

Frame frameOf(int number, const std::string& scene) {
    Frame f;
    f.number = number;
    f.label = frameLabel(number);
    f.scene = scene;
    return f;
}

// The frames: a printf pattern over --frames, or a list of scene files numbered from --frames'
// first frame (default 1).
std::vector<Frame> framesOf(const Options& o) {
    std::vector<Frame> frames;
    const bool pattern = o.scenes.size() == 1 && isPattern(o.scenes[0]);
    if (pattern && o.frames.empty())
        throw deep::Error(o.scenes[0] + ": a scene pattern needs --frames FIRST-LAST");
    if (pattern) {
        for (int n : parseFrameRange(o.frames))
            frames.push_back(frameOf(n, expandPattern(o.scenes[0], n)));
    } else {
        std::vector<int> numbers;
        if (!o.frames.empty()) numbers = parseFrameRange(o.frames);
        if (!numbers.empty() && numbers.size() != o.scenes.size())
            throw deep::Error("--frames " + o.frames + " names " + std::to_string(numbers.size()) +
                              " frames but " + std::to_string(o.scenes.size()) +
                              " scene files are given");
        for (std::size_t i = 0; i < o.scenes.size(); ++i) {
            const int n = numbers.empty() ? int(i) + 1 : numbers[i];
            if (isPattern(o.scenes[i]))
                throw deep::Error(o.scenes[i] + ": a scene pattern must be the only scene given");
            frames.push_back(frameOf(n, o.scenes[i]));
        }
    }
    for (Frame& f : frames) {
        if (f.scene.find_first_of("\t\n") != std::string::npos)
            throw deep::Error(f.scene + ": a scene path with a tab or newline cannot be farmed");
        std::error_code ec;
        if (!fs::is_regular_file(f.scene, ec))
            throw deep::Error(f.scene + ": scene not found (frame " + std::to_string(f.number) +
                              ")");
        f.scene = fs::absolute(f.scene).lexically_normal().string();
    }
    return frames;
}

Plan makePlan(const Options& o) {
    Plan plan;
    plan.out = absoluteFolder(o.out);
    plan.mode = o.local ? "local" : "slurm";
    parseTileGrid(o.tiles, plan.columns, plan.rows);
    int w = 0, h = 0;
    if (!o.resolution.empty()) parseResolution(o.resolution, w, h);
    int task = 0;
    for (Frame f : framesOf(o)) {
        if (o.resolution.empty()) sceneResolution(f.scene, w, h);
        f.width = w;
        f.height = h;
        f.tiles = splitFrame(w, h, plan.columns, plan.rows);
        for (Tile& t : f.tiles) t.task = task++;
        plan.frames.push_back(f);
    }
    return plan;
}

void checkTools(const Pipeline& pipe) {
    std::vector<std::string> tools = {"deeprender", "exrdeepmerge"};
    if (!pipe.collapse.empty()) tools.push_back("exrdeepcollapse");
    if (!pipe.flatten.empty()) tools.push_back("exrdeepflatten");
    for (const std::string& t : tools) {
        const std::string path = pipe.binDir + "/" + t;
        if (::access(path.c_str(), X_OK) != 0)
            throw deep::Error(path +
                              ": not found (--bin-dir names the folder of the toolkit's tools)");
    }
}

void checkRenderArgs(const std::vector<std::string>& args) {
    for (const std::string& a : args)
        for (const char* own : {"-o", "--output", "--crop", "--threads", "--force", "--resolution"})
            if (a == own || a.rfind(std::string(own) + "=", 0) == 0)
                throw deep::Error("--render-args: " + a + " is set by deepfarm itself");
}

// Makes the output folder ready: a previous job there is replaced only with --force, and never
// while its Slurm jobs are still queued or running.
void prepareFolder(const Plan& plan, bool force) {
    const fs::path out(plan.out);
    std::error_code ec;
    if (fs::exists(out / "farm.json", ec)) {
        if (!force)
            throw deep::Error(plan.out +
                              ": already holds a deepfarm job (farm.json); --force replaces it");
        const Plan old = readPlan(plan.out);
        if (old.mode == "slurm") {
            std::vector<std::string> ids;
            for (const Frame& f : old.frames) {
                ids.push_back(f.arrayJob);
                ids.push_back(f.mergeJob);
            }
            const JobStates jobs = queryJobs(ids);
            std::vector<std::string> active;
            for (const auto& [id, state] : jobs.state) {
                const std::string job = id.substr(0, id.find('_'));
                if (!isFinalState(state) &&
                    std::find(active.begin(), active.end(), job) == active.end())
                    active.push_back(job);
            }
            if (!active.empty()) {
                std::string list;
                for (const std::string& id : active) list += (list.empty() ? "" : ", ") + id;
                throw deep::Error(plan.out + ": jobs " + list +
                                  " of the previous submission are still queued or running; "
                                  "scancel them first");
            }
        }
        for (const char* dir : {"tiles", "logs", "status", "scripts"})
            fs::remove_all(out / dir, ec);
        fs::remove(out / "tasks.tsv", ec);
    }
    fs::create_directories(out, ec);
    if (ec) throw deep::Error(plan.out + ": cannot create the folder: " + ec.message());
    for (const Frame& f : plan.frames)
        deeptools::checkOutput((out / framePath(f)).string(), {}, force);
}

void savePlan(const Plan& plan) {
    deeptools::writeAtomically(plan.out + "/farm.json", [&](const std::string& temp) {
        writeFile(temp, toJson(plan).dump(1) + "\n", false);
    });
}

// Polls until every frame is final: status files twice a second, squeue (which a busy cluster
// should not be asked too often) every 2 s at first and every 30 s at most.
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

int submitCommand(Options& o) {
    o.pipe.binDir = o.binDir.empty() ? ownFolder() : absoluteFolder(o.binDir);
    o.pipe.renderArgs = splitWords(o.renderArgs);
    if (!o.resolution.empty()) {
        int w = 0, h = 0;
        parseResolution(o.resolution, w, h);
        o.pipe.renderArgs.insert(o.pipe.renderArgs.begin(), {"--resolution", o.resolution});
    }
    checkRenderArgs(splitWords(o.renderArgs));
    checkTools(o.pipe);
    Plan plan = makePlan(o);
    if (!o.local) {
        const Captured probe = capture({"sbatch", "--version"});
        if (probe.status != 0)
            throw deep::Error("sbatch: cannot run it (is Slurm installed here? --local runs the "
                              "same job without it)");
    }
    prepareFolder(plan, o.common.force);
    writeJobFiles(plan, o.pipe);
    savePlan(plan);
    std::size_t tasks = 0;
    for (const Frame& f : plan.frames) tasks += f.tiles.size();

    if (o.local) {
        const int cores = o.common.threads > 0
                              ? o.common.threads
                              : int(std::max(1u, std::thread::hardware_concurrency()));
        const int slots = std::max(1, cores / o.slurm.cpusPerTask);
        runLocally(plan, slots, o.slurm.cpusPerTask, o.common.quiet);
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
    return finishWith(plan, report);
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
           "scenes", o.scenes,
           "Scene files, one a frame, or one printf pattern (shot.%04d.json) with --frames")
        ->required();
    sub->add_option("-o,--output", o.out, "Output folder (on a filesystem every node shares)")
        ->required();
    sub->add_option("--frames", o.frames,
                    "FIRST-LAST: the pattern's frames, or the list's numbers (default 1-N)");
    sub->add_option("--tiles", o.tiles,
                    "Tile grid COLUMNSxROWS: one task a tile a frame (default 2x2)");
    sub->add_option("--resolution", o.resolution,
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
    sub->add_flag("--local", o.local,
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

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        if (sub->parsed()) return submitCommand(o);
        return statusCommand(o);
    });
}
