// exrdeepcollapse: collapse a deep image's samples into clusters (one sample each), and say what
// it cost: sample counts, file sizes and the flattened error.
#include "atomic_output.h"
#include "cli.h"
#include "quality.h"
#include "value_warning.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flatten_difference.h>
#include <deep/stream_ops.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace {

struct Options {
    std::string input, output, part, preset = "exact", idChannel, normalChannels = "N.x,N.y,N.z";
    std::string zTolerance, colorTolerance, alphaTolerance, normalTolerance; // "": the preset's
    std::string search;  // "": the library's default
    std::string quality; // "": no preset
    int maxSamples = -1; // -1: the preset's
    bool zRelative = false;
    bool noReport = false; // skip the flattened error (two flattens a block)
    deep::WorkLimits limits;
    deeptools::CommonOptions common;
};

// A tolerance: a number >= 0, or "off" (the key does not separate hits); "" keeps `preset`.
std::optional<float> tolerance(const std::string& text, const char* option,
                               std::optional<float> preset) {
    if (text.empty()) return preset;
    if (text == "off") return std::nullopt;
    std::size_t used = 0;
    float v = -1.0f;
    try {
        v = std::stof(text, &used);
    } catch (const std::exception&) {
    }
    if (used != text.size() || !(v >= 0.0f))
        throw deep::Error(std::string(option) + ": expected a number >= 0 or 'off', got '" + text +
                          "'");
    return v;
}

std::array<std::string, 3> threeNames(const std::string& list) {
    std::array<std::string, 3> out;
    std::size_t start = 0;
    for (int k = 0; k < 3; ++k) {
        const std::size_t comma = list.find(',', start);
        if ((k < 2) == (comma == std::string::npos))
            throw deep::Error("--normal-channels: expected three names");
        out[std::size_t(k)] =
            list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        start = comma + 1;
    }
    return out;
}

double percent(double a, double b) {
    return b > 0 ? 100.0 * a / b : 0.0;
}

} // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{
        "Collapse a deep OpenEXR image: the samples of each pixel are grouped into clusters that\n"
        "agree on every enabled key (flags always; with --preset exact, the default, depth, "
        "colour\n"
        "and alpha with tolerance 0, which changes nothing in the flattened image), and each\n"
        "cluster becomes one sample with the OR of its masks, min Z, max ZBack and the mean of "
        "its\n"
        "per-subpixel composites. --max-samples then merges, in each pixel, the pairs that change\n"
        "the flattened pixel least. --preset recommended: depth 1% relative, alpha 0.01, colour\n"
        "averaged, K 16 (docs/collapse.md); options given override the preset.\n"
        "Prints sample counts, file sizes and the flattened error (--no-report: not measured).",
        "exrdeepcollapse"};
    deeptools::setUpApp(
        app, "exrdeepcollapse render.exr -o small.exr --preset recommended --id-channel id\n"
             "  exrdeepcollapse render.exr -o smaller.exr --quality draft");
    app.add_option("input", o.input, "Deep OpenEXR file")->required();
    app.add_option("-o,--output", o.output, "Output deep OpenEXR file")->required();
    app.add_option("--preset", o.preset, "exact (default) or recommended")
        ->check(CLI::IsMember({"exact", "recommended"}));
    deeptools::addQualityOption(
        app, o.quality,
        "draft: --preset recommended --max-samples 4; preview: --preset "
        "recommended; final: exact, the default; options given override it");
    app.add_option("--max-samples", o.maxSamples, "At most K samples a pixel (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--search", o.search,
                   "How --max-samples picks merges: queue (near-linear) or greedy (every "
                   "candidate measured exactly, slow on dense pixels); default: the library's")
        ->check(CLI::IsMember({"queue", "greedy"}));
    app.add_option("--z-tolerance", o.zTolerance,
                   "Spread of Z (and of ZBack) in a cluster, or 'off'");
    app.add_flag("--z-relative", o.zRelative,
                 "--z-tolerance is a fraction of the cluster's nearest depth");
    app.add_option("--id-channel", o.idChannel,
                   "Never cluster samples whose values in this channel differ");
    app.add_option("--normal-tolerance", o.normalTolerance,
                   "Angle in degrees between normals, or 'off' (the default)");
    app.add_option("--normal-channels", o.normalChannels,
                   "Normal channels for --normal-tolerance (default N.x,N.y,N.z)");
    app.add_option("--color-tolerance", o.colorTolerance,
                   "Spread of the premultiplied per-subpixel colour in a cluster, or 'off'");
    app.add_option("--alpha-tolerance", o.alphaTolerance,
                   "Spread of the per-subpixel alpha in a cluster, or 'off'");
    app.add_option("--part", o.part, "Part to read, by index or name (default 0)");
    app.add_flag("--no-report", o.noReport,
                 "Do not measure the flattened error (it flattens the input and the output)");
    deeptools::addWorkLimitOptions(app, o.limits);
    deeptools::addCommonOptions(app, o.common, true, true);

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        if (!o.quality.empty()) {
            deeptools::presetUnlessGiven(app, "--preset", o.preset,
                                         o.quality == "final" ? "exact" : "recommended");
            if (o.quality == "draft")
                deeptools::presetUnlessGiven(app, "--max-samples", o.maxSamples, 4);
        }
        deep::CollapseOptions co = o.preset == "recommended" ? deep::CollapseOptions::recommended()
                                                             : deep::CollapseOptions::exact();
        co.depthTolerance = tolerance(o.zTolerance, "--z-tolerance", co.depthTolerance);
        if (!o.zTolerance.empty() || o.zRelative) co.depthRelative = o.zRelative;
        co.colorTolerance = tolerance(o.colorTolerance, "--color-tolerance", co.colorTolerance);
        co.alphaTolerance = tolerance(o.alphaTolerance, "--alpha-tolerance", co.alphaTolerance);
        co.normalTolerance = tolerance(o.normalTolerance, "--normal-tolerance", co.normalTolerance);
        co.normalChannels = threeNames(o.normalChannels);
        co.byId = !o.idChannel.empty();
        co.idChannel = o.idChannel;
        if (o.maxSamples >= 0) co.maxSamples = o.maxSamples;
        if (!o.search.empty())
            co.search =
                o.search == "queue" ? deep::CollapseSearch::Queue : deep::CollapseSearch::Greedy;
        co.threads = o.common.threads;
        co.limits = o.limits;
        deeptools::checkOutput(o.output, {o.input}, o.common.force);
        deep::ReadOptions ro;
        ro.threads = o.common.threads;
        deeptools::setPart(ro, o.part);
        // Streamed: a pixel's clusters depend on that pixel alone, so blocks of rows go through
        // one at a time, and the output's channels are the input's (ZBack when it has ZBack).
        deep::DeepRowReader reader(o.input, ro);
        deeptools::Progress progress("exrdeepcollapse", 0, o.common.quiet);
        deep::CollapseStats stats;
        std::vector<double> errors; // per pixel, for the flattened error
        std::vector<std::string> compared;
        const deep::BlockEdit edit = [&](deep::DeepImage& block, deep::DeepImage& result) {
            deep::CollapseStats s;
            result = deep::collapse(block, co, &s);
            stats.inputSamples += s.inputSamples;
            stats.outputSamples += s.outputSamples;
            stats.copiedSamples += s.copiedSamples;
            stats.layeringRepairs += s.layeringRepairs;
            stats.limitMerges += s.limitMerges;
            stats.pixelsOverLimit += s.pixelsOverLimit;
            stats.maxMergeCost = std::max(stats.maxMergeCost, s.maxMergeCost);
            if (!o.noReport)
                compared =
                    deep::appendFlattenDifferences(block, result, {{}, o.common.threads}, errors);
        };
        deep::WriteOptions wo;
        wo.keepCompression = true;
        wo.threads = o.common.threads;
        deep::StreamOptions so;
        so.threads = o.common.threads;
        so.countValues = true;
        // collapse() runs a block's rows in parallel, one row a task: a block of the default size
        // can be a single row of a dense image, which leaves the other cores idle. Two rows a
        // thread, on average.
        const deep::Box2i& dw = reader.dataWindow();
        if (!dw.isEmpty()) {
            const std::uint64_t rowSamples =
                reader.sampleCount() / std::uint64_t(dw.max.y - dw.min.y + 1);
            const int threads = tbb::this_task_arena::max_concurrency();
            so.blockSamples = std::max(so.blockSamples, rowSamples * std::uint64_t(2 * threads));
        }
        so.progress = progress.callback();
        // A file without ZBack gets one when a cluster or a merge makes a volume, which a streamed
        // file would have to know from its first block: such inputs are read whole, unless the
        // options keep points points (depth tolerance 0, no limit).
        const bool pointsStay =
            co.depthTolerance && *co.depthTolerance == 0.0f && co.maxSamples == 0;
        const char* treatment = "those samples are copied unclustered (docs/robustness.md)";
        if (reader.shape().hasZBack() || pointsStay) {
            const deep::Box2i& window = reader.dataWindow();
            deep::StreamReport report;
            deeptools::writeAtomically(o.output, [&](const std::string& temp) {
                report = deep::editFile(reader, temp, window, window, edit, wo, so);
            });
            progress.finish();
            deeptools::warnHostileValues("exrdeepcollapse", o.input, report.values[0], treatment);
        } else {
            deep::DeepImage image = deep::readDeepImage(o.input, ro);
            deeptools::warnHostileValues("exrdeepcollapse", o.input, image, treatment,
                                         o.common.threads);
            deep::DeepImage collapsed;
            co.progress = progress.callback();
            try {
                edit(image, collapsed);
                progress.finish();
            } catch (const deep::Error& e) {
                throw deep::Error(o.input + ": " + e.what());
            }
            deeptools::writeAtomically(o.output, [&](const std::string& temp) {
                deep::writeDeepImage(temp, collapsed, wo);
            });
        }
        const deep::FlattenDifference d =
            deep::summarizeFlattenDifferences(errors, std::move(compared));
        const double inSize = double(std::filesystem::file_size(o.input));
        const double outSize = double(std::filesystem::file_size(o.output));
        std::printf("samples:         %llu -> %llu (%.1f%%)\n",
                    (unsigned long long)stats.inputSamples, (unsigned long long)stats.outputSamples,
                    percent(double(stats.outputSamples), double(stats.inputSamples)));
        std::printf("file size:       %.0f -> %.0f bytes (%.1f%%)\n", inSize, outSize,
                    percent(outSize, inSize));
        if (o.noReport)
            std::printf("flattened error: not measured (--no-report)\n");
        else
            std::printf("flattened error: max %.6g, mean %.6g, 99th percentile %.6g (%zu of %zu "
                        "pixels changed)\n",
                        d.max, d.mean, d.p99, d.differingPixels, d.pixels);
        if (co.maxSamples > 0)
            std::printf("sample limit:    %llu merges, measured cost at most %.6g a pixel, %llu "
                        "pixels above %d\n",
                        (unsigned long long)stats.limitMerges, stats.maxMergeCost,
                        (unsigned long long)stats.pixelsOverLimit, co.maxSamples);
        if (stats.copiedSamples)
            std::printf("copied:          %llu additive or invalid samples, unchanged\n",
                        (unsigned long long)stats.copiedSamples);
        return 0;
    });
}
