#include "farm_plan.h"

#include "frame_range.h"

#include <deep/error.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace deepfarm {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string frameLabel(int number) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04d", number);
    return buf;
}

std::string framePath(const Frame& f) {
    return "frame." + f.label + ".exr";
}
std::string tileStem(const Frame& f, const Tile& t) {
    return "frame." + f.label + "." + t.name;
}
std::string tilePath(const Frame& f, const Tile& t) {
    return "tiles/" + tileStem(f, t) + ".exr";
}
std::string tileLog(const Frame& f, const Tile& t) {
    return "logs/" + tileStem(f, t) + ".log";
}
std::string tileStatus(const Frame& f, const Tile& t) {
    return "status/" + tileStem(f, t) + ".rc";
}
std::string tileRun(const Frame& f, const Tile& t) {
    return "status/" + tileStem(f, t) + ".run";
}
std::string mergeLog(const Frame& f) {
    return "logs/frame." + f.label + ".merge.log";
}
std::string mergeStatus(const Frame& f) {
    return "status/frame." + f.label + ".merge.rc";
}

std::string arrayJobOf(const Frame& f, const Tile& t) {
    return t.arrayJob.empty() ? f.arrayJob : t.arrayJob;
}
std::string taskIdOf(const Frame& f, const Tile& t) {
    const int index = t.arrayJob.empty() ? t.task - f.arrayOffset : t.arrayIndex;
    return arrayJobOf(f, t) + "_" + std::to_string(index);
}

std::string compLog(const Frame& f) {
    return "logs/frame." + f.label + ".comp.log";
}
std::string compStatus(const Frame& f) {
    return "status/frame." + f.label + ".comp.rc";
}

std::string absoluteFolder(const std::string& path) {
    std::string s = fs::absolute(path).lexically_normal().string();
    while (s.size() > 1 && s.back() == '/') s.pop_back();
    return s;
}

void parseResolution(const std::string& s, int& w, int& h) {
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 || h < 1)
        throw deep::Error("--resolution: expected WIDTHxHEIGHT, got \"" + s + "\"");
}

void sceneResolution(const std::string& scene, int& w, int& h) {
    std::ifstream in(scene);
    if (!in) throw deep::Error(scene + ": cannot open the scene");
    Json j = Json::parse(in, nullptr, false, true);
    if (j.is_discarded() || !j.is_object()) throw deep::Error(scene + ": not valid JSON");
    w = 640;
    h = 360;
    const auto camera = j.find("camera");
    if (camera == j.end() || !camera->is_object()) return;
    const auto r = camera->find("resolution");
    if (r == camera->end()) return;
    if (!r->is_array() || r->size() != 2 || !(*r)[0].is_number_integer() ||
        !(*r)[1].is_number_integer() || (*r)[0].get<int>() < 1 || (*r)[1].get<int>() < 1)
        throw deep::Error(scene + ": camera.resolution: expected two positive integers");
    w = (*r)[0].get<int>();
    h = (*r)[1].get<int>();
}

namespace {

Frame frameOf(int number, const std::string& scene) {
    Frame f;
    f.number = number;
    f.label = frameLabel(number);
    f.scene = scene;
    return f;
}

std::vector<Frame> framesOf(const PlanRequest& o) {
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

} // namespace

Plan makePlan(const PlanRequest& o) {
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

std::string planJson(const Plan& p) {
    Json frames = Json::array();
    for (const Frame& f : p.frames) {
        Json tiles = Json::array();
        for (const Tile& t : f.tiles) {
            Json tile = {{"name", t.name}, {"crop", {t.x0, t.y0, t.x1, t.y1}}, {"task", t.task}};
            if (!t.arrayJob.empty()) {
                tile["array_job"] = t.arrayJob;
                tile["array_index"] = t.arrayIndex;
            }
            tiles.push_back(tile);
        }
        frames.push_back({{"frame", f.number},
                          {"label", f.label},
                          {"scene", f.scene},
                          {"resolution", {f.width, f.height}},
                          {"tiles", tiles},
                          {"array_job", f.arrayJob},
                          {"array_offset", f.arrayOffset},
                          {"merge_job", f.mergeJob}});
        if (!p.comp.empty()) {
            frames.back()["comp_job"] = f.compJob;
            frames.back()["comp_index"] = f.compIndex;
        }
    }
    const TaskResources& r = p.resources;
    const Json resources = {
        {"cpus_per_task", r.cpusPerTask}, {"mem", r.memory},      {"time", r.time},
        {"partition", r.partition},       {"account", r.account}, {"max_running", r.maxRunning},
        {"sbatch_args", r.sbatchArgs}};
    const Json j = {{"deepfarm", 1},        {"out", p.out},   {"mode", p.mode},
                    {"columns", p.columns}, {"rows", p.rows}, {"resources", resources},
                    {"resumes", p.resumes}, {"comp", p.comp}, {"frames", frames}};
    return j.dump(1) + "\n";
}

Plan readPlan(const std::string& outDir) {
    const std::string file = (fs::path(outDir) / "farm.json").string();
    std::ifstream in(file);
    if (!in) throw deep::Error(outDir + ": no deepfarm job here (no farm.json)");
    try {
        const Json j = Json::parse(in);
        Plan p;
        p.out = j.at("out").get<std::string>();
        p.mode = j.at("mode").get<std::string>();
        p.columns = j.at("columns").get<int>();
        p.rows = j.at("rows").get<int>();
        // Jobs written before resume existed have neither: the defaults are what they asked for
        // unless submit was given other resources.
        if (j.contains("resources")) {
            const Json& r = j.at("resources");
            p.resources.cpusPerTask = r.at("cpus_per_task").get<int>();
            p.resources.memory = r.at("mem").get<std::string>();
            p.resources.time = r.at("time").get<std::string>();
            p.resources.partition = r.at("partition").get<std::string>();
            p.resources.account = r.at("account").get<std::string>();
            p.resources.maxRunning = r.at("max_running").get<int>();
            p.resources.sbatchArgs = r.at("sbatch_args").get<std::vector<std::string>>();
        }
        p.resumes = j.value("resumes", 0);
        p.comp = j.value("comp", std::string());
        for (const Json& jf : j.at("frames")) {
            Frame f;
            f.number = jf.at("frame").get<int>();
            f.label = jf.at("label").get<std::string>();
            f.scene = jf.at("scene").get<std::string>();
            f.width = jf.at("resolution").at(0).get<int>();
            f.height = jf.at("resolution").at(1).get<int>();
            f.arrayJob = jf.at("array_job").get<std::string>();
            f.arrayOffset = jf.at("array_offset").get<int>();
            f.mergeJob = jf.at("merge_job").get<std::string>();
            f.compJob = jf.value("comp_job", std::string());
            f.compIndex = jf.value("comp_index", 0);
            for (const Json& jt : jf.at("tiles")) {
                Tile t;
                t.name = jt.at("name").get<std::string>();
                t.x0 = jt.at("crop").at(0).get<int>();
                t.y0 = jt.at("crop").at(1).get<int>();
                t.x1 = jt.at("crop").at(2).get<int>();
                t.y1 = jt.at("crop").at(3).get<int>();
                t.task = jt.at("task").get<int>();
                if (jt.contains("array_job")) {
                    t.arrayJob = jt.at("array_job").get<std::string>();
                    t.arrayIndex = jt.at("array_index").get<int>();
                }
                f.tiles.push_back(t);
            }
            p.frames.push_back(f);
        }
        // The folder may have moved since submission (status reads it where it is now).
        p.out = fs::absolute(outDir).lexically_normal().string();
        return p;
    } catch (const std::exception& e) {
        throw deep::Error(file + ": not a deepfarm job description: " + e.what());
    }
}

} // namespace deepfarm
