// exrdeepholdout: bake a holdout's occlusion into a deep image (a true, attenuating holdout).
#include "atomic_output.h"
#include "cli.h"
#include "flat_output.h"
#include "value_warning.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>

int main(int argc, char** argv) {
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
    deep::WorkLimits limits;
    deeptools::addWorkLimitOptions(app, limits);
    deeptools::addCommonOptions(app, common, true, true);
    return deeptools::runTool(app, argc, argv, &common, [&] {
        deeptools::checkOutput(output, {src, mask}, common.force);
        deep::ReadOptions ro;
        ro.threads = common.threads;
        deeptools::setPart(ro, part);
        const deep::DeepImage in = deep::readDeepImage(src, ro);
        deep::ReadOptions rh;
        rh.threads = common.threads;
        deeptools::setPart(rh, holdoutPart);
        const deep::DeepImage h = deep::readDeepImage(mask, rh);
        const char* treatment = "repaired as flatten reads them where the holdout has samples, "
                                "kept elsewhere (docs/robustness.md)";
        deeptools::warnHostileValues("exrdeepholdout", src, in, treatment, common.threads);
        deeptools::warnHostileValues("exrdeepholdout", mask, h, treatment, common.threads);
        deep::HoldoutOptions ho;
        ho.threads = common.threads;
        ho.limits = limits;
        deeptools::Progress progress("exrdeepholdout", 0, common.quiet);
        ho.progress = progress.callback();
        const deep::DeepImage held = deeptools::namingFile(
            src + " held out by " + mask, [&] { return deep::holdout(in, h, ho); });
        progress.finish();
        deeptools::writeAtomically(output, [&](const std::string& temp) {
            if (flat) {
                deep::FlattenOptions fo;
                fo.threads = common.threads;
                fo.depth = !deeptools::isDisplayFormat(output);
                fo.limits = limits;
                deeptools::writeFlatImage(temp, deep::flatten(held, fo));
            } else {
                deep::WriteOptions wo;
                wo.threads = common.threads;
                deep::writeDeepImage(temp, held, wo);
            }
        });
        return 0;
    });
}
