// exrdeeprecolor: the colour of a flat beauty image onto the samples of a deep image (Nuke's
// DeepRecolor).
#include "atomic_output.h"
#include "cli.h"
#include "flat_input.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/recolor.h>
#include <deep/stream_ops.h>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
    std::string deepPath, flatPath, output, part, distribute = "alpha";
    bool targetAlpha = false;
    deeptools::CommonOptions common;
    CLI::App app{
        "Recolour a deep image from a flat beauty: each colour channel the beauty has is shared\n"
        "among each pixel's samples by their contribution to the flattened alpha (or, with\n"
        "--distribute colour, in proportion to their own colour), so that the deep image\n"
        "flattens to the beauty. Colour channels the deep image lacks are added. With\n"
        "--target-alpha the sample alphas are rescaled first so that the flattened alpha is\n"
        "the beauty's.",
        "exrdeeprecolor"};
    deeptools::setUpApp(
        app, "exrdeeprecolor deep_alpha.exr beauty_denoised.exr -o deep_rgba.exr --target-alpha");
    app.add_option("deep", deepPath, "Deep OpenEXR file")->required();
    app.add_option("flat", flatPath,
                   "Flat beauty (premultiplied; EXR or any format OpenImageIO reads)")
        ->required();
    app.add_option("-o,--output", output, "Output deep EXR")->required();
    app.add_flag("--target-alpha", targetAlpha,
                 "Rescale sample alphas so the flattened alpha matches the beauty's");
    app.add_option("--distribute", distribute, "alpha (DeepRecolor, default) or colour")
        ->check(CLI::IsMember({"alpha", "colour", "color"}));
    app.add_option("--part", part, "Part of the deep file to read, by index or name (default 0)");
    deep::WorkLimits limits;
    deeptools::addWorkLimitOptions(app, limits);
    deeptools::addCommonOptions(app, common);

    return deeptools::runTool(app, argc, argv, &common, [&] {
        deeptools::checkOutput(output, {deepPath, flatPath}, common.force);
        deep::ReadOptions ro;
        ro.threads = common.threads;
        deeptools::setPart(ro, part);
        // Streamed: recolouring is per pixel, so blocks of rows go through one at a time.
        deep::DeepRowReader reader(deepPath, ro);
        const deep::FlatImage beauty = deeptools::readFlatImage(flatPath);
        deep::RecolorOptions o;
        o.targetAlpha = targetAlpha;
        o.distribution = distribute == "alpha" ? deep::RecolorDistribution::Alpha
                                               : deep::RecolorDistribution::Color;
        o.limits = limits;
        deep::RecolorStats stats;
        const deep::BlockEdit edit = [&](deep::DeepImage& block, deep::DeepImage& result) {
            deep::RecolorStats s;
            result = deep::recolor(block, beauty, o, &s);
            stats.lostPixels += s.lostPixels;
            stats.unreachedAlpha += s.unreachedAlpha;
        };
        deep::WriteOptions wo;
        wo.threads = common.threads;
        deep::StreamOptions so;
        so.threads = common.threads;
        const deep::Box2i& window = reader.dataWindow();
        deeptools::writeAtomically(output, [&](const std::string& temp) {
            deep::editFile(reader, temp, window, window, edit, wo, so);
        });
        if (stats.lostPixels)
            std::fprintf(stderr,
                         "exrdeeprecolor: warning: %s: %zu pixel(s) of the beauty have colour "
                         "where no deep sample shows\n",
                         flatPath.c_str(), stats.lostPixels);
        if (stats.unreachedAlpha)
            std::fprintf(stderr,
                         "exrdeeprecolor: warning: %s: in %zu pixel(s) the samples cannot reach "
                         "the beauty's alpha\n",
                         flatPath.c_str(), stats.unreachedAlpha);
        return 0;
    });
}
