// exrdeepflatten: flatten a deep OpenEXR image (with subpixel masks) to a flat image.
#include "atomic_output.h"
#include "cli.h"
#include "flat_output.h"
#include "quality.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/pixel_filter.h>
#include <deep/stream_ops.h>

#include <cstdio>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

struct Options {
    std::string input, output, mode = "analytic", filter = "box", part, channels, quality;
    int steps = 4, bits = 0;
    float filterWidth = 0.0f;
    bool half = false, linear = false, legacy = false, noDepth = false;
    deeptools::CommonOptions common;
    deep::WorkLimits limits;
};

std::vector<std::string> splitList(const std::string& s) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= s.size()) {
        const std::size_t comma = s.find(',', start);
        const std::string item =
            s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (!item.empty()) out.push_back(item);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

} // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
    // The streamed blocks free and allocate buffers of a few MB each: served from the heap
    // rather than mapped afresh (and faulted in again) every block. 32 MB is glibc's largest.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
    Options o;
    CLI::App app{
        "Flatten a deep OpenEXR image to a flat one, resolving overlaps per subpixel.\n"
        "Samples with 8x8 subpixel masks (deepabuf.sp1/sp2, deepmeta.flags) are composited\n"
        "per subpixel; legacy deep files flatten as OpenEXR 2.0 defines.",
        "exrdeepflatten"};
    deeptools::setUpApp(app, "exrdeepflatten shot.exr -o shot.png --filter gaussian\n"
                             "  exrdeepflatten shot.exr -o quick.exr --quality draft");
    app.add_option("input", o.input, "Deep OpenEXR file")->required();
    app.add_option("-o,--output", o.output,
                   "Output: .exr (float, or --half), .png/.tif/.jpg (display-referred)")
        ->required();
    app.add_option("--mode", o.mode, "analytic (exact, default) or numeric (slices per interval)")
        ->check(CLI::IsMember({"analytic", "numeric"}));
    app.add_option("--steps", o.steps, "Slices per depth interval in numeric mode")
        ->check(CLI::Range(1, 100000));
    deeptools::addQualityOption(app, o.quality,
                                "draft: --mode numeric --steps 1; preview and final: analytic, "
                                "the default; --mode and --steps override it");
    app.add_option("--filter", o.filter, "Pixel filter: box, gaussian, blackman-harris, mitchell")
        ->check(CLI::IsMember({"box", "gaussian", "blackman-harris", "mitchell"}));
    app.add_option("--filter-width", o.filterWidth,
                   "Filter diameter in pixels (0 = the filter's default)")
        ->check(CLI::Range(0.0f, 64.0f));
    app.add_option("--channels", o.channels,
                   "Comma-separated channels to output (default: colour and alpha)");
    app.add_option("--part", o.part, "Part to read, by index or name (default 0)");
    app.add_flag("--half", o.half, "EXR output: half-float channels (Z stays float)");
    app.add_flag("--linear", o.linear, "PNG/TIFF/JPEG output: no sRGB transfer");
    app.add_option("--bits", o.bits, "PNG/TIFF output bits per channel: 8 or 16")
        ->check(CLI::IsMember({8, 16}));
    app.add_flag("--legacy", o.legacy,
                 "Ignore masks and flags: the OpenEXR 2.0 result, for comparison");
    app.add_flag("--no-depth", o.noDepth, "Do not output a Z channel");
    deeptools::addWorkLimitOptions(app, o.limits);
    deeptools::addCommonOptions(app, o.common, true, true);

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        if (!o.quality.empty()) {
            deeptools::presetUnlessGiven(app, "--mode", o.mode,
                                         o.quality == "draft" ? "numeric" : "analytic");
            deeptools::presetUnlessGiven(app, "--steps", o.steps, o.quality == "draft" ? 1 : 4);
        }
        deeptools::checkOutput(o.output, {o.input}, o.common.force);
        deep::ReadOptions ro;
        ro.threads = o.common.threads;
        deeptools::setPart(ro, o.part);
        // Streamed: a few blocks of rows in memory, never the whole deep image.
        deep::DeepRowReader reader(o.input, ro);

        deep::FlattenOptions fo;
        fo.mode = o.mode == "numeric" ? deep::FlattenMode::Numeric : deep::FlattenMode::Analytic;
        fo.steps = o.steps;
        fo.filter = deep::parsePixelFilter(o.filter);
        fo.filterWidth = o.filterWidth;
        fo.channels = splitList(o.channels);
        fo.depth = !o.noDepth && !deeptools::isDisplayFormat(o.output);
        fo.legacy = o.legacy;
        fo.threads = o.common.threads;
        deeptools::Progress progress("exrdeepflatten", 0, o.common.quiet);
        progress.showRate("rows", deeptools::fileMegabytes({o.input}));
        deep::StreamOptions so;
        so.threads = o.common.threads;
        so.progress = progress.callback();
        deep::FlattenStats stats;
        fo.limits = o.limits;
        deeptools::FlatOutputOptions wo;
        wo.half = o.half;
        wo.linear = o.linear;
        wo.bits = o.bits;
        wo.threads = o.common.threads;
        auto warn = [&] {
            if (stats.nonFiniteValues || stats.alphaClamped || stats.badDepths)
                std::fprintf(stderr,
                             "exrdeepflatten: warning: %s: sanitised %zu non-finite value(s) (as "
                             "0), %zu alpha(s) outside [0,1] (clamped), %zu bad depth(s)\n",
                             o.input.c_str(), stats.nonFiniteValues, stats.alphaClamped,
                             stats.badDepths);
        };
        if (deeptools::isExrOutput(o.output)) {
            // Each block of rows is written while the next ones are read and flattened.
            deeptools::writeAtomically(o.output, [&](const std::string& temp) {
                deep::flattenFileTo(reader, temp, fo, deeptools::exrWriteOptions(wo), so, &stats);
            });
            progress.finish();
            warn();
            return 0;
        }
        const deep::FlatImage flat = deep::flattenFile(reader, fo, so, &stats);
        progress.finish();
        warn();
        deeptools::writeAtomically(
            o.output, [&](const std::string& temp) { deeptools::writeFlatImage(temp, flat, wo); });
        return 0;
    });
}
