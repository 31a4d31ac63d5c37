// exrdeepinfo: what a deep OpenEXR file holds (parts, channels, sample counts, flags, masks) and
// whether its samples are in the order the file claims.
#include "cli.h"
#include "describe.h"
#include "pixel_dump.h"

#include <deep/error.h>

#include <cstdio>
#include <string>
#include <vector>

using exrdeepinfo::Json;

namespace {

std::string str(const Json& j) {
    return j.is_string() ? j.get<std::string>() : j.dump();
}
std::string window(const Json& w) {
    return "(" + str(w["min"][0]) + " " + str(w["min"][1]) + ") - (" + str(w["max"][0]) + " " +
           str(w["max"][1]) + ")";
}

void printText(const Json& d) {
    const int w = d["data_window"]["max"][0].get<int>() - d["data_window"]["min"][0].get<int>() + 1;
    const int h = d["data_window"]["max"][1].get<int>() - d["data_window"]["min"][1].get<int>() + 1;
    std::string chans, coverage;
    for (const Json& c : d["channels"])
        chans += (chans.empty() ? "" : ", ") + str(c["name"]) + " " + str(c["type"]) + " " +
                 str(c["role"]) + (c.contains("alpha") ? " (alpha " + str(c["alpha"]) + ")" : "");
    for (int n = 0; n < 65; ++n)
        if (d["mask_coverage"][n] != 0)
            coverage += std::string(coverage.empty() ? "" : " ") +
                        (n ? std::to_string(n) : "legacy") + ":" + str(d["mask_coverage"][n]);
    std::printf("part %d \"%s\" (%s):\n", d["part"].get<int>(), str(d["part_name"]).c_str(),
                str(d["type"]).c_str());
    std::printf("  data window     %s, %d x %d\n", window(d["data_window"]).c_str(), w, h);
    std::printf("  display window  %s\n", window(d["display_window"]).c_str());
    std::printf("  compression     %s\n", str(d["compression"]).c_str());
    std::printf("  channels        %s\n", chans.c_str());
    std::printf("  samples         %s in %s of %s pixels\n", str(d["samples"]).c_str(),
                str(d["pixels_with_samples"]).c_str(), str(d["pixels"]).c_str());
    std::printf("  samples/pixel   max %s, mean %.4f (%.4f over pixels with samples)\n",
                str(d["max_samples_per_pixel"]).c_str(), d["mean_samples_per_pixel"].get<double>(),
                d["mean_samples_per_nonempty_pixel"].get<double>());
    std::printf("  masks           %s\n", d["has_masks"].get<bool>()
                                              ? "yes (subpixel mask and flag channels)"
                                              : "no (legacy: every sample covers the whole pixel)");
    std::printf(
        "  flags           hard surface %s, volumetric %s, matte %s, additive %s, partial %s, "
        "unknown bits %s\n",
        str(d["hard_surface"]).c_str(), str(d["volumetric"]).c_str(), str(d["matte"]).c_str(),
        str(d["additive"]).c_str(), str(d["partial_count"]).c_str(),
        str(d["unknown_flags"]).c_str());
    std::printf("  depth           point %s, volume %s, bad %s\n", str(d["point_samples"]).c_str(),
                str(d["volume_samples"]).c_str(), str(d["bad_depth"]).c_str());
    std::printf("  mask coverage   %s (bits set:samples)\n",
                coverage.empty() ? "-" : coverage.c_str());
    std::printf("  tidy/sorted/non-overlapping: measured %s, deepImageState says %s%s\n",
                str(d["state_measured"]).c_str(), str(d["state_claimed"]).c_str(),
                d["state_attribute"].get<bool>() ? "" : " (attribute absent)");
}

// Dumps one pixel of the chosen deep part (the first deep part by default).
void pixel(const std::string& file, const std::string& partArg, const Imath::V2i& xy, bool json,
           int threads) {
    deep::ReadOptions ro = deeptools::readOptions(partArg, threads);
    if (partArg.empty()) {
        ro.part = -1;
        for (const auto& p : deep::listParts(file))
            if (p.deep) {
                ro.part = p.index;
                break;
            }
        if (ro.part < 0) throw deep::Error(file + ": not a deep image (no deep part)");
    }
    const deep::DeepImage image = deep::readDeepImage(file, ro);
    deeptools::PixelJson d = deeptools::namingFile(
        file, [&] { return deeptools::pixelDump(image, xy.x, xy.y, threads); });
    if (json) {
        deeptools::PixelJson head = {{"file", file},
                                     {"part", ro.partName.empty()
                                                  ? deeptools::PixelJson(ro.part)
                                                  : deeptools::PixelJson(ro.partName)}};
        head.update(d);
        std::printf("%s\n", head.dump().c_str());
    } else {
        std::printf("%s: %s", file.c_str(), deeptools::pixelText(d).c_str());
    }
    std::fflush(stdout);
}

// Describes the chosen deep parts of one file; throws deep::Error on the first failure.
void info(const std::string& file, const std::string& partArg, bool json, int threads) {
    const std::vector<deep::PartInfo> parts = deep::listParts(file);
    Json list = Json::array();
    for (const auto& p : parts)
        list.push_back({{"index", p.index}, {"name", p.name}, {"type", p.type}, {"deep", p.deep}});
    if (!json) {
        std::printf("%s: %zu part%s\n", file.c_str(), parts.size(), parts.size() == 1 ? "" : "s");
        for (const auto& p : parts)
            std::printf("  %d \"%s\" %s%s\n", p.index, p.name.c_str(), p.type.c_str(),
                        p.deep ? " (deep)" : "");
    }
    std::vector<deep::PartInfo> chosen;
    for (const auto& p : parts) {
        const bool byIndex =
            !partArg.empty() && partArg.find_first_not_of("0123456789") == std::string::npos;
        if (partArg.empty() ? p.deep
            : byIndex       ? std::to_string(p.index) == partArg
                            : p.name == partArg)
            chosen.push_back(p);
    }
    if (chosen.empty())
        throw deep::Error(file + (partArg.empty() ? ": not a deep image (no deep part)"
                                                  : ": no part " + partArg));
    if (!chosen[0].deep)
        throw deep::Error(file + ": part " + partArg + " is not a deep image (type " +
                          chosen[0].type + ")");
    for (const auto& p : chosen) {
        const Json d = exrdeepinfo::describe(file, list, p, threads);
        if (json)
            std::printf("%s\n", d.dump().c_str());
        else
            printText(d);
        std::fflush(stdout);
    }
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{"Shows the parts, channels, sample counts, flags, mask coverage and sample order\n"
                 "of deep OpenEXR files. With --json, prints one JSON object per line for each\n"
                 "deep part described (see docs/exrdeepinfo.md). With --pixel X,Y, dumps that\n"
                 "pixel's samples instead.",
                 "exrdeepinfo"};
    deeptools::setUpApp(
        app, "exrdeepinfo shot.exr --part 1 --json\n  exrdeepinfo shot.exr --pixel 80,60");
    deeptools::CommonOptions common;
    std::vector<std::string> files;
    std::string part;
    bool json = false;
    std::string pixelArg;
    app.add_option("files", files, "Deep EXR files")->required();
    app.add_option("--part", part, "Part index or name (default: every deep part)");
    app.add_flag("--json", json, "One JSON object per line per part");
    app.add_option("--pixel", pixelArg,
                   "X,Y: that pixel's samples in depth order, masks drawn 8x8, and its flattened "
                   "value (with --json one object per file)")
        ->check([](const std::string& v) {
            try {
                deeptools::parsePixel(v);
                return std::string();
            } catch (const deep::Error& e) {
                return std::string(e.what());
            }
        });
    deeptools::addCommonOptions(app, common, false);
    return deeptools::runTool(app, argc, argv, &common, [&] {
        int rc = 0;
        for (const auto& f : files) {
            try {
                if (pixelArg.empty())
                    info(f, part, json, common.threads);
                else
                    pixel(f, part, deeptools::parsePixel(pixelArg), json, common.threads);
            } catch (const std::exception& e) {
                std::string m = e.what();
                if (m.compare(0, f.size(), f) != 0) m = f + ": " + m;
                for (char& c : m)
                    if (c == '\n' || c == '\r') c = ' ';
                std::fflush(stdout);
                std::fprintf(stderr, "exrdeepinfo: %s\n", m.c_str());
                rc = 1;
            }
        }
        return rc;
    });
}
