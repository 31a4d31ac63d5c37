// exrdeepholdout: bake a holdout's occlusion into a deep image (a true, attenuating holdout).
#include "atomic_output.h"
#include "cli.h"
#include "flat_output.h"
#include "heap_policy.h"
#include "value_warning.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/stream_ops.h>

int main(int argc, char** argv) {
    deeptools::mapLargeBlocksAlone();
    std::string src, mask, output, part, holdoutPart;
    bool flat = false;
    deeptools::CommonOptions common;
    CLI::App app{
        "Hold SRC out by HOLDOUT: every sample of SRC is attenuated by what HOLDOUT absorbs in\n"
        "front of it, per subpixel, with depth overlaps split exactly. The result holds no\n"
        "holdout samples, and flattens like SRC merged with HOLDOUT marked matte.",
        "exrdeepholdout"};
    deeptools::setUpApp(app, "exrdeepholdout character.exr set.exr -o character_held.exr");
    app.add_option("src", src, "Deep image to hold out")->required();
    app.add_option("holdout", mask, "Deep image that holds it out (its alpha is used)")->required();
    app.add_option("-o,--output", output,
                   "Output: deep .exr, or with --flat a flat .exr/.png/.tif/.jpg")
        ->required();
    app.add_flag("--flat", flat, "Write the flattened result instead of a deep image");
    app.add_option("--part", part, "Part of SRC to read, by index or name");
    app.add_option("--holdout-part", holdoutPart, "Part of HOLDOUT to read, by index or name");
    int zipLevel = -1;
    app.add_option("--zip-level", zipLevel,
                   "zlib level of a deep output's ZIPS compression: 1 fastest ... 9 smallest "
                   "(default OpenEXR's; docs/streaming.md measures the trade)")
        ->check(CLI::Range(1, 9));
    std::string method = "exact";
    app.add_option("--method", method,
                   "exact (default): cut at the holdout's depths, per subpixel group, exactly. "
                   "Approximations, faster and smaller (no cuts; each sample scaled whole per "
                   "subpixel group; docs/compositing.md measures their error): average (by the "
                   "holdout's transmittance averaged over the sample's depth range), front (by "
                   "it at the sample's front, Nuke's DeepMerge holdout's factor)")
        ->check(CLI::IsMember({"exact", "average", "front"}));
    deep::WorkLimits limits;
    deeptools::addWorkLimitOptions(app, limits);
    deeptools::addCommonOptions(app, common, true, true);
    return deeptools::runTool(app, argc, argv, &common, [&] {
        deeptools::checkOutput(output, {src, mask}, common.force);
        deep::ReadOptions ro;
        ro.threads = common.threads;
        deeptools::setPart(ro, part);
        deep::ReadOptions rh;
        rh.threads = common.threads;
        deeptools::setPart(rh, holdoutPart);
        // Streamed: both read in lock-step, a few blocks of rows at a time.
        deep::DeepRowReader in(src, ro);
        deep::DeepRowReader h(mask, rh);
        deep::HoldoutOptions ho;
        ho.limits = limits;
        if (method == "front") ho.method = deep::HoldoutMethod::AtFront;
        if (method == "average") ho.method = deep::HoldoutMethod::Averaged;
        deeptools::Progress progress("exrdeepholdout", 0, common.quiet);
        progress.showRate("rows", deeptools::fileMegabytes({src, mask}));
        deep::StreamOptions so;
        so.threads = common.threads;
        so.progress = deeptools::trimmingHeap(progress.callback());
        so.countValues = true;
        deep::StreamReport report;
        deeptools::writeAtomically(output, [&](const std::string& temp) {
            if (flat) {
                deep::FlattenOptions fo;
                fo.depth = !deeptools::isDisplayFormat(output);
                fo.limits = limits;
                const deep::FlatImage image =
                    deep::holdoutFileFlat(in, h, ho, fo, so, nullptr, &report);
                progress.finish();
                deeptools::writeFlatImage(temp, image);
            } else {
                deep::WriteOptions wo;
                wo.threads = common.threads;
                wo.zipLevel = zipLevel;
                report = deep::holdoutFile(in, h, temp, ho, wo, so);
                progress.finish();
            }
            const char* treatment = "repaired as flatten reads them where the holdout has "
                                    "samples, kept elsewhere (docs/robustness.md)";
            deeptools::warnHostileValues("exrdeepholdout", src, report.values[0], treatment);
            deeptools::warnHostileValues("exrdeepholdout", mask, report.values[1], treatment);
        });
        return 0;
    });
}
