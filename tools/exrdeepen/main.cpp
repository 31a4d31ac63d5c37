// exrdeepen: a deep image with one sample per pixel from a flat image (Nuke's DeepFromImage).
#include "atomic_output.h"
#include "cli.h"
#include "flat_input.h"

#include <deep/deepen.h>
#include <deep/error.h>
#include <deep/exr_io.h>

#include <cmath>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
    std::string input, output, zChannel;
    float z = 1.0f;
    bool unpremultiplied = false, fullMask = false, hardSurface = false;
    deeptools::CommonOptions common;
    CLI::App app{
        "Make a deep image from a flat one: every pixel becomes one point sample holding its\n"
        "values, at the depth of its Z channel (or --z-channel NAME), or at a constant depth\n"
        "(--z VALUE, also the default, 1, when the image has no Z). Pixels whose values are all\n"
        "0 get no sample; a NaN depth drops the pixel (reported).",
        "exrdeepen"};
    deeptools::setUpApp(app, "exrdeepen matte_painting.exr -o matte_painting_deep.exr --z 1000");
    app.add_option("input", input, "Flat image (EXR, or any format OpenImageIO reads)")->required();
    app.add_option("-o,--output", output, "Output deep EXR")->required();
    auto* zOpt = app.add_option("--z", z, "Constant depth for every sample");
    auto* zc = app.add_option("--z-channel", zChannel,
                              "Channel holding the depth (default Z when present)");
    zOpt->excludes(zc);
    app.add_flag("--unpremultiplied", unpremultiplied,
                 "The input's colour is not premultiplied by its alpha");
    app.add_flag("--full-mask", fullMask,
                 "Give samples the full subpixel mask (and write mask channels)");
    app.add_flag("--hard-surface", hardSurface, "Flag samples as hard surfaces");
    deeptools::addCommonOptions(app, common);

    return deeptools::runTool(app, argc, argv, &common, [&] {
        deeptools::checkOutput(output, {input}, common.force);
        const deep::FlatImage flat = deeptools::readFlatImage(input);
        deep::DeepenOptions o;
        o.constantDepth = zOpt->count() > 0;
        o.depth = z;
        o.zChannel = zChannel;
        o.premultiplied = !unpremultiplied;
        o.fullMask = fullMask;
        o.hardSurface = hardSurface;
        o.threads = common.threads;
        if (!o.zChannel.empty() && flat.findChannel(o.zChannel) < 0)
            throw deep::Error(input + ": no channel '" + o.zChannel + "' for --z-channel");
        deep::DeepenStats stats;
        const deep::DeepImage deepImage = deep::deepen(flat, o, &stats);
        if (stats.nanDepths)
            std::fprintf(stderr,
                         "exrdeepen: warning: %s: %zu pixel(s) with a NaN depth got no sample\n",
                         input.c_str(), stats.nanDepths);
        deep::WriteOptions wo;
        wo.threads = common.threads;
        deeptools::writeAtomically(
            output, [&](const std::string& temp) { deep::writeDeepImage(temp, deepImage, wo); });
        return 0;
    });
}
