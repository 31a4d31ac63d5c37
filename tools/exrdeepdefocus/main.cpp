// exrdeepdefocus: thin-lens depth of field on a deep image (deep/defocus.h): every sample is
// scattered over its circle of confusion as deep samples, so a blurred foreground edge shows the
// background samples it hid. Flat output by default, deep with --deep.
#include "atomic_output.h"
#include "cli.h"
#include "flat_output.h"
#include "quality.h"
#include "value_warning.h"

#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/stream_ops.h>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace {

struct Options {
    std::string input, output, part, method = "scatter", idChannel = "id", quality = "8";
    std::optional<double> focalLength, fStop, focusDistance, filmback;
    double sceneUnit = 1.0;
    int blades = 0, width = 0;
    double rotation = 0;
    float maxRadius = 32.0f, depthTolerance = 0.01f, valueTolerance = 0.02f, volumeSlice = 0.5f,
          volumeSliceRatio = 0.5f;
    bool deep = false, half = false;
    deep::WorkLimits limits;
    deeptools::CommonOptions common;
};

} // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{
        "Defocus a deep OpenEXR image through a thin lens (depth of field): each sample is spread\n"
        "over its circle of confusion r = A |1/F - 1/z| P pixels (A = focal length / 2 f-stop, F "
        "the\n"
        "focus distance, z the sample's depth, P = width * focal length / filmback) as deep "
        "samples\n"
        "with subpixel masks; occlusion between them is resolved by depth when flattening, so "
        "hidden\n"
        "background samples show through a blurred foreground edge (docs/defocus.md).\n"
        "Camera values not given default to the file's attributes: focus (metres), aperture\n"
        "(f-stops), effectiveFocalLength / nominalFocalLength / pinholeFocalLength (mm),\n"
        "sensorOverallDimensions (mm); then to 50 mm, f/2.8, a 36 mm filmback.",
        "exrdeepdefocus"};
    deeptools::setUpApp(app, "exrdeepdefocus render.exr -o dof.png --focal-length 50 --fstop 1.4 "
                             "--focus-distance 6\n"
                             "  exrdeepdefocus render.exr -o look.png --focus-distance 6 "
                             "--quality draft");
    app.add_option("input", o.input, "Deep OpenEXR file (depth Z in scene units)")->required();
    app.add_option("-o,--output", o.output,
                   "Output: flat .exr/.png/.tif/.jpg, or a deep .exr with --deep")
        ->required();
    app.add_option("--focal-length", o.focalLength, "Focal length in mm")
        ->check(CLI::PositiveNumber);
    app.add_option("--fstop", o.fStop, "f-number (aperture diameter = focal length / f-number)")
        ->check(CLI::PositiveNumber);
    app.add_option("--focus-distance", o.focusDistance,
                   "Depth of the plane in focus, scene units (like Z)")
        ->check(CLI::PositiveNumber);
    app.add_option("--filmback", o.filmback, "Horizontal filmback width in mm")
        ->check(CLI::PositiveNumber);
    app.add_option("--scene-unit", o.sceneUnit, "Metres per scene unit (default 1)")
        ->check(CLI::PositiveNumber);
    app.add_option("--width", o.width,
                   "Image width in pixels the camera is for (default: the display window's)")
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--blades", o.blades, "Aperture blades: 0 = disk (default), 3 to 64 = polygon")
        ->check(CLI::Range(0, 64));
    app.add_option("--rotation", o.rotation, "Polygon rotation in degrees, counter-clockwise");
    app.add_option("--max-radius", o.maxRadius,
                   "Clamp circles of confusion to this radius (pixels)")
        ->check(CLI::Range(0.0f, 4096.0f));
    app.add_option("--quality", o.quality,
                   "Scatter: lattice cells a pixel side for blurs over a pixel, 1, 2, 4 or 8 "
                   "(every subpixel; default); or a preset: draft (--method gather), preview "
                   "(2), final (8); --method overrides the preset's")
        ->check(CLI::IsMember({"1", "2", "4", "8", "draft", "preview", "final"}));
    app.add_option("--method", o.method, "scatter (default) or gather (fast whole-pixel preview)")
        ->check(CLI::IsMember({"scatter", "gather"}));
    app.add_option("--depth-tolerance", o.depthTolerance,
                   "Relative depth gap within which scattered pieces add up as one surface")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option("--value-tolerance", o.valueTolerance,
                   "Subpixels of a layer within this share one output sample (0 = equal only)")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option(
           "--volume-slice", o.volumeSlice,
           "Cut thick volume samples where their CoC crosses a multiple of this (px; 0 = never)")
        ->check(CLI::Range(0.0f, 64.0f));
    app.add_option("--volume-slice-ratio", o.volumeSliceRatio,
                   "Slices of this fraction of the CoC where wider than --volume-slice (0 = never)")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option("--id-channel", o.idChannel,
                   "UINT channel separating surfaces when present (default id; '' for none)");
    app.add_flag("--deep", o.deep, "Write the defocused deep image instead of flattening it");
    app.add_flag("--half", o.half, "Flat EXR output: half-float channels");
    app.add_option("--part", o.part, "Part to read, by index or name (default 0)");
    deeptools::addWorkLimitOptions(app, o.limits);
    deeptools::addCommonOptions(app, o.common, true, true);

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        if (o.quality == "draft") deeptools::presetUnlessGiven(app, "--method", o.method, "gather");
        deeptools::checkOutput(o.output, {o.input}, o.common.force);
        if (o.deep && deeptools::isDisplayFormat(o.output))
            throw deep::Error(o.output + ": --deep needs an .exr output");
        deep::ReadOptions ro;
        ro.threads = o.common.threads;
        deeptools::setPart(ro, o.part);
        // Streamed: blocks of rows with the rows the blur reaches above and below, never the
        // whole deep image.
        deep::DeepRowReader reader(o.input, ro);
        const deep::DeepImage& image = reader.shape();

        deep::DefocusCamera base;
        base.sceneUnitMetres = o.sceneUnit;
        std::vector<std::string> used;
        deep::DefocusCamera cam = deep::defocusCameraFromHeader(image.header(), base, &used);
        if (o.focalLength) cam.focalLengthMm = *o.focalLength;
        if (o.fStop) cam.fStop = *o.fStop;
        if (o.focusDistance) cam.focusDistance = *o.focusDistance;
        if (o.filmback) cam.filmbackWidthMm = *o.filmback;
        const bool focusFromFile =
            std::find(used.begin(), used.end(), std::string("focus")) != used.end();
        if (!o.focusDistance && !focusFromFile)
            throw deep::Error(o.input + ": no 'focus' attribute: give --focus-distance");
        const deep::Box2i& display = image.displayWindow();
        cam.imageWidthPx = o.width ? o.width : display.max.x - display.min.x + 1;
        cam.aperture.blades = o.blades;
        cam.aperture.rotationDegrees = o.rotation;
        cam.validate();

        deep::DefocusOptions opt;
        opt.method =
            o.method == "gather" ? deep::DefocusMethod::Gather : deep::DefocusMethod::Scatter;
        opt.quality = o.quality == "draft" || o.quality == "preview" ? 2
                      : o.quality == "final"                         ? 8
                                                                     : std::stoi(o.quality);
        opt.maxRadiusPx = o.maxRadius;
        opt.depthTolerance = o.depthTolerance;
        opt.valueTolerance = o.valueTolerance;
        opt.volumeSlicePx = o.volumeSlice;
        opt.volumeSliceRatio = o.volumeSliceRatio;
        opt.idChannel = o.idChannel;
        opt.threads = o.common.threads;
        opt.limits = o.limits;
        deeptools::Progress progress("exrdeepdefocus", 0, o.common.quiet);
        opt.progress = progress.callback();
        if (!o.common.quiet) {
            std::string from;
            for (const std::string& u : used) from += (from.empty() ? "" : ", ") + u;
            std::fprintf(stderr,
                         "exrdeepdefocus: %.4g mm f/%.3g focused at %.4g, filmback %.4g mm, %d px "
                         "wide (%.4g px a unit at depth 1)%s%s\n",
                         cam.focalLengthMm, cam.fStop, cam.focusDistance, cam.filmbackWidthMm,
                         cam.imageWidthPx, cam.pixelsPerUnit(),
                         from.empty() ? "" : "; from the file: ", from.c_str());
        }
        deep::DefocusStats stats;
        deep::StreamOptions so;
        so.threads = o.common.threads;
        so.progress = opt.progress;
        so.countValues = true;
        deep::StreamReport report;
        if (o.deep) {
            deep::WriteOptions wo;
            wo.threads = o.common.threads;
            deeptools::writeAtomically(o.output, [&](const std::string& temp) {
                report = deep::defocusFile(reader, temp, cam, opt, wo, so, &stats);
            });
        }
        deep::FlatImage flat;
        if (!o.deep) {
            deep::FlattenOptions fo;
            fo.depth = !deeptools::isDisplayFormat(o.output);
            fo.threads = o.common.threads;
            fo.limits = o.limits;
            flat = deep::defocusFileFlat(reader, cam, opt, fo, so, &stats, nullptr, &report);
        }
        progress.finish();
        if (!o.common.quiet) {
            const std::string clamped =
                stats.clampedSamples
                    ? " (" + std::to_string(stats.clampedSamples) + " clamped to --max-radius)"
                    : "";
            std::fprintf(stderr,
                         "exrdeepdefocus: %llu samples -> %llu in %.2f s; largest CoC %.3g px%s; "
                         "%llu in focus\n",
                         (unsigned long long)stats.inputSamples,
                         (unsigned long long)stats.outputSamples, stats.seconds, stats.maxCocPx,
                         clamped.c_str(), (unsigned long long)stats.inFocusSamples);
        }

        if (!report.values.empty())
            deeptools::warnHostileValues("exrdeepdefocus", o.input, report.values[0],
                                         "non-finite values count as 0, alphas are clamped, "
                                         "samples with a NaN depth are dropped",
                                         o.common.quiet);
        if (o.deep) return 0;
        deeptools::FlatOutputOptions wo;
        wo.half = o.half;
        deeptools::writeAtomically(
            o.output, [&](const std::string& temp) { deeptools::writeFlatImage(temp, flat, wo); });
        return 0;
    });
}
