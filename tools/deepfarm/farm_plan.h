// deepfarm's plan of a job: which scene each frame renders, how a frame splits into tiles, which
// task renders which tile, and the names every output gets. The plan is saved as farm.json in the
// output folder so that `deepfarm status` (and --wait) can read it back.
#pragma once

#include <deep/error.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace deepfarm {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

/// One tile of a frame: inclusive pixel corners, named by its row and column ("r0c1").
struct Tile {
    std::string name;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int task = 0; ///< index into tasks.tsv (and the Slurm array, minus the array's offset)
    std::string crop() const {
        return std::to_string(x0) + "," + std::to_string(y0) + "," + std::to_string(x1) + "," +
               std::to_string(y1);
    }
};

struct Frame {
    int number = 0;
    std::string label; ///< the number with at least 4 digits: output names use it
    std::string scene; ///< absolute path
    int width = 0, height = 0;
    std::vector<Tile> tiles;
    std::string arrayJob; ///< Slurm job id of the array holding this frame's tiles ("" locally)
    int arrayOffset = 0;  ///< task index of the array's index 0
    std::string mergeJob; ///< Slurm job id of the frame's merge job
};

struct Plan {
    std::string out;            ///< absolute output folder
    std::string mode = "slurm"; ///< "slurm" or "local"
    int columns = 1, rows = 1;
    std::vector<Frame> frames;
};

inline std::string frameLabel(int number) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04d", number);
    return buf;
}

// Output names, all relative to the output folder.
inline std::string framePath(const Frame& f) {
    return "frame." + f.label + ".exr";
}
inline std::string tileStem(const Frame& f, const Tile& t) {
    return "frame." + f.label + "." + t.name;
}
inline std::string tilePath(const Frame& f, const Tile& t) {
    return "tiles/" + tileStem(f, t) + ".exr";
}
inline std::string tileLog(const Frame& f, const Tile& t) {
    return "logs/" + tileStem(f, t) + ".log";
}
inline std::string tileStatus(const Frame& f, const Tile& t) {
    return "status/" + tileStem(f, t) + ".rc";
}
inline std::string mergeLog(const Frame& f) {
    return "logs/frame." + f.label + ".merge.log";
}
inline std::string mergeStatus(const Frame& f) {
    return "status/frame." + f.label + ".merge.rc";
}

/// "A-B" or "A" (frame numbers >= 0) as the list of numbers.
inline std::vector<int> parseFrameRange(const std::string& s) {
    int a = -1, b = -1;
    char dash = 0, extra = 0;
    const int n = std::sscanf(s.c_str(), "%d%c%d%c", &a, &dash, &b, &extra);
    if (n == 1 && s.find_first_not_of("0123456789") == std::string::npos)
        b = a;
    else if (n != 3 || dash != '-' || s.find_first_not_of("0123456789-") != std::string::npos)
        throw deep::Error("--frames: expected FIRST-LAST or FRAME, got \"" + s + "\"");
    if (a < 0 || b < a || b - a >= 100000)
        throw deep::Error("--frames: " + s + " is not a range of frame numbers");
    std::vector<int> out;
    for (int f = a; f <= b; ++f) out.push_back(f);
    return out;
}

/// "CxR" (columns x rows), both 1..256.
inline void parseTileGrid(const std::string& s, int& columns, int& rows) {
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &columns, &x, &rows, &extra) != 3 || x != 'x' ||
        columns < 1 || rows < 1 || columns > 256 || rows > 256)
        throw deep::Error("--tiles: expected COLUMNSxROWS (1 to 256 each), got \"" + s + "\"");
}

/// True when `s` holds one printf integer conversion (%d, %4d or %04d); "%%" is a literal %.
inline bool isPattern(const std::string& s) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s[i] == '%') {
            if (i + 1 < s.size() && s[i + 1] == '%')
                ++i;
            else
                return true;
        }
    return false;
}

/// The pattern with its one conversion replaced by `frame`; anything else is an error.
inline std::string expandPattern(const std::string& pattern, int frame) {
    std::string out;
    bool used = false;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            out += pattern[i];
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out += '%';
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        const bool zero = j < pattern.size() && pattern[j] == '0';
        if (zero) ++j;
        int width = 0;
        while (j < pattern.size() && std::isdigit((unsigned char)pattern[j]) && width < 100)
            width = width * 10 + (pattern[j++] - '0');
        if (used || j >= pattern.size() || pattern[j] != 'd')
            throw deep::Error(pattern +
                              ": a scene pattern takes one %d, %4d or %04d (the frame number)");
        std::string number = std::to_string(frame);
        if (int(number.size()) < width)
            number.insert(0, std::size_t(width) - number.size(), zero ? '0' : ' ');
        out += number;
        used = true;
        i = j;
    }
    return out;
}

/// Tiles of a WxH frame in a columns x rows grid (rows from the top, as EXR's y): column i spans
/// [floor(i W / columns), floor((i + 1) W / columns) - 1], so every pixel is in exactly one tile.
inline std::vector<Tile> splitFrame(int width, int height, int columns, int rows) {
    if (columns > width || rows > height)
        throw deep::Error("--tiles: a " + std::to_string(columns) + "x" + std::to_string(rows) +
                          " grid does not fit a " + std::to_string(width) + "x" +
                          std::to_string(height) + " frame");
    std::vector<Tile> tiles;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < columns; ++c) {
            Tile t;
            t.name = "r" + std::to_string(r) + "c" + std::to_string(c);
            t.x0 = int(long(c) * width / columns);
            t.x1 = int(long(c + 1) * width / columns) - 1;
            t.y0 = int(long(r) * height / rows);
            t.y1 = int(long(r + 1) * height / rows) - 1;
            tiles.push_back(t);
        }
    return tiles;
}

/// "WxH" (positive) as numbers.
inline void parseResolution(const std::string& s, int& w, int& h) {
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 || h < 1)
        throw deep::Error("--resolution: expected WIDTHxHEIGHT, got \"" + s + "\"");
}

/// The camera resolution a scene file asks for (deeprender's default 640x360 when it names none).
/// Only this field is read here; deeprender checks the rest when the tile renders.
inline void sceneResolution(const std::string& scene, int& w, int& h) {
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

inline Json toJson(const Plan& p) {
    Json frames = Json::array();
    for (const Frame& f : p.frames) {
        Json tiles = Json::array();
        for (const Tile& t : f.tiles)
            tiles.push_back(
                {{"name", t.name}, {"crop", {t.x0, t.y0, t.x1, t.y1}}, {"task", t.task}});
        frames.push_back({{"frame", f.number},
                          {"label", f.label},
                          {"scene", f.scene},
                          {"resolution", {f.width, f.height}},
                          {"tiles", tiles},
                          {"array_job", f.arrayJob},
                          {"array_offset", f.arrayOffset},
                          {"merge_job", f.mergeJob}});
    }
    return {{"deepfarm", 1},        {"out", p.out},   {"mode", p.mode},
            {"columns", p.columns}, {"rows", p.rows}, {"frames", frames}};
}

/// Reads OUT/farm.json back; a missing or damaged file is a one-line error naming it.
inline Plan readPlan(const std::string& outDir) {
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
            for (const Json& jt : jf.at("tiles")) {
                Tile t;
                t.name = jt.at("name").get<std::string>();
                t.x0 = jt.at("crop").at(0).get<int>();
                t.y0 = jt.at("crop").at(1).get<int>();
                t.x1 = jt.at("crop").at(2).get<int>();
                t.y1 = jt.at("crop").at(3).get<int>();
                t.task = jt.at("task").get<int>();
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
