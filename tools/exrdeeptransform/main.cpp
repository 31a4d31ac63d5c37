// exrdeeptransform: translate, scale, rotate or apply any 2D affine matrix to a deep image,
// resampling the subpixel masks (docs/transform.md).
#include "atomic_output.h"
#include "cli.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/transform.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

// "a,b,..." as exactly n finite numbers.
std::vector<double> numbers(const std::string& text, std::size_t n, const char* option) {
    std::vector<double> out;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        std::size_t used = 0;
        double v = 0;
        try {
            v = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != item.size() || !std::isfinite(v))
            throw deep::Error(std::string(option) + ": '" + text + "' is not a list of numbers");
        out.push_back(v);
    }
    if (out.size() != n)
        throw deep::Error(std::string(option) + ": expected " + std::to_string(n) +
                          " comma-separated numbers, got '" + text + "'");
    return out;
}

} // namespace

int main(int argc, char** argv) {
    std::string input, output, part, translate, scale, matrix, center, filter = "nearest";
    double rotate = 0;
    int boxPoints = 4;
    deeptools::CommonOptions common;
    CLI::App app{
        "Transform a deep image in screen space: each output subpixel takes the samples under its\n"
        "centre (nearest) or its coverage by area (box: partial-coverage flags), so masks stay\n"
        "meaningful. Depths and channel values are unchanged. Pixel coordinates, y down, pixel\n"
        "centres at +0.5; the matrix maps input to output: x' = a x + b y + c, y' = d x + e y + "
        "f.\n"
        "Integer and 1/8-pixel translations and quarter turns are exact.",
        "exrdeeptransform"};
    deeptools::setUpApp(app, "exrdeeptransform shot.exr -o moved.exr --translate 12.5,-3.25");
    app.add_option("input", input, "Deep OpenEXR file")->required();
    app.add_option("-o,--output", output, "Output deep EXR")->required();
    auto* t =
        app.add_option("--translate", translate, "X,Y: move by X pixels right and Y pixels down");
    auto* s = app.add_option("--scale", scale, "S or SX,SY: scale about the centre");
    auto* r = app.add_option("--rotate", rotate,
                             "DEG: rotate counter-clockwise (on screen) about the centre");
    auto* m =
        app.add_option("--matrix", matrix, "a,b,c,d,e,f: x' = a x + b y + c, y' = d x + e y + f");
    t->excludes(s)->excludes(r)->excludes(m);
    s->excludes(r)->excludes(m);
    r->excludes(m);
    app.add_option("--center", center,
                   "X,Y: centre of --scale and --rotate (default: the display window's centre)");
    app.add_option("--filter", filter, "nearest (exact masks, default) or box (area coverage)")
        ->check(CLI::IsMember({"nearest", "box"}));
    app.add_option("--box-points", boxPoints,
                   "box: sample points per subpixel side (1, 2, 4, 8, 16)")
        ->check(CLI::IsMember({1, 2, 4, 8, 16}));
    app.add_option("--part", part, "Part to read, by index or name (default 0)");
    deeptools::addCommonOptions(app, common, true, true);

    return deeptools::runTool(app, argc, argv, &common, [&] {
        if (translate.empty() && scale.empty() && matrix.empty() && r->count() == 0)
            throw deep::Error(
                "give one of --translate, --scale, --rotate or --matrix (see --help)");
        deeptools::checkOutput(output, {input}, common.force);
        deep::ReadOptions ro;
        ro.threads = common.threads;
        deeptools::setPart(ro, part);
        const deep::DeepImage image = deep::readDeepImage(input, ro);

        const deep::Box2i& disp = image.displayWindow();
        double cx = 0.5 * (disp.min.x + disp.max.x + 1), cy = 0.5 * (disp.min.y + disp.max.y + 1);
        if (!center.empty()) {
            const std::vector<double> c = numbers(center, 2, "--center");
            cx = c[0], cy = c[1];
        }
        deep::Affine2D xf;
        if (!translate.empty()) {
            const std::vector<double> v = numbers(translate, 2, "--translate");
            xf = deep::Affine2D::translate(v[0], v[1]);
        } else if (!scale.empty()) {
            std::vector<double> v;
            try {
                v = numbers(scale, 1, "--scale");
                v.push_back(v[0]);
            } catch (const deep::Error&) {
                v = numbers(scale, 2, "--scale");
            }
            xf = deep::Affine2D::scale(v[0], v[1], cx, cy);
        } else if (!matrix.empty()) {
            const std::vector<double> v = numbers(matrix, 6, "--matrix");
            xf = {v[0], v[1], v[2], v[3], v[4], v[5]};
        } else {
            if (!std::isfinite(rotate)) throw deep::Error("--rotate: the angle must be finite");
            xf = deep::Affine2D::rotate(rotate, cx, cy);
        }
        deep::TransformOptions to;
        to.filter = deep::parseTransformFilter(filter);
        to.boxPoints = boxPoints;
        to.threads = common.threads;
        deeptools::Progress progress("exrdeeptransform", 0, common.quiet);
        to.progress = progress.callback();
        const deep::DeepImage moved = deep::transform(image, xf, to);
        progress.finish();

        deep::WriteOptions wo;
        wo.threads = common.threads;
        deeptools::writeAtomically(
            output, [&](const std::string& temp) { deep::writeDeepImage(temp, moved, wo); });
        return 0;
    });
}
