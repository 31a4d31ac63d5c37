// exrdeepedit: per-sample edits of one deep image: matte and hard-surface flags on selected
// samples, coverage premultiplication, crop by box and by depth.
#include "atomic_output.h"
#include "cli.h"
#include "value_warning.h"

#include <deep/coverage.h>
#include <deep/crop.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flag_edit.h>
#include <deep/stream_ops.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace {

// Splits "a,b,c" into exactly n numbers; throws deep::Error naming the option otherwise.
std::vector<double> numbers(const std::string& text, std::size_t n, const char* option) {
    std::vector<double> v;
    std::size_t at = 0;
    while (at <= text.size()) {
        const std::size_t comma = std::min(text.find(',', at), text.size());
        std::size_t used = 0;
        const std::string item = text.substr(at, comma - at);
        try {
            v.push_back(std::stod(item, &used));
        } catch (const std::exception&) {
            used = std::string::npos;
        }
        if (used != item.size())
            throw deep::Error(std::string(option) + ": not a number: '" + item + "'");
        at = comma + 1;
    }
    if (v.size() != n)
        throw deep::Error(std::string(option) + ": expected " + std::to_string(n) +
                          " comma-separated numbers");
    return v;
}

} // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "Edits the samples of a deep OpenEXR image. In this order: --crop keeps a pixel box; "
        "--zrange without a flag option keeps the samples in a depth range (--outside: out of "
        "it), splitting volume samples at its ends; the flag options set or clear the matte "
        "and hard-surface flags of the selected samples (all samples, or those chosen by "
        "--select-id and/or --zrange; --outside and --invert take complements), changing no "
        "colour; --premult-coverage / --unpremult-coverage scale every sample's colour and "
        "alpha by its mask coverage (for tools that ignore masks, and back).",
        "exrdeepedit"};
    deeptools::setUpApp(
        app, "exrdeepedit fx.exr -o fx_matte.exr --set-matte --select-id id=3 --zrange 10,20");
    deeptools::CommonOptions common;
    std::string input, output, part, selectId, crop, zrange;
    bool setMatte = false, clearMatte = false, setHard = false, clearHard = false;
    bool premult = false, unpremult = false, outside = false, invert = false;
    app.add_option("input", input, "Deep EXR input")->required();
    app.add_option("-o,--output", output, "Output deep EXR")->required();
    app.add_option("--part", part, "Part index or name to read (default 0)");
    auto* sm = app.add_flag("--set-matte", setMatte, "Mark the selected samples matte (holdout)");
    app.add_flag("--clear-matte", clearMatte, "Clear the matte mark of the selected samples")
        ->excludes(sm);
    auto* sh = app.add_flag("--set-hard-surface", setHard,
                            "Mark the selected samples hard surface (linear)");
    app.add_flag("--clear-hard-surface", clearHard, "Mark the selected samples volumetric (log)")
        ->excludes(sh);
    auto* pc =
        app.add_flag("--premult-coverage", premult, "Multiply colour and alpha by mask coverage");
    app.add_flag("--unpremult-coverage", unpremult, "Divide colour and alpha by mask coverage")
        ->excludes(pc);
    app.add_option("--select-id", selectId,
                   "Select samples whose CHANNEL equals VALUE (CHANNEL=VALUE)");
    app.add_option("--crop", crop, "Keep pixels X0,Y0,X1,Y1 (inclusive, like a data window)");
    app.add_option("--zrange", zrange,
                   "Depth range NEAR,FAR (inclusive): selects, or crops without flag options");
    app.add_flag("--outside", outside, "With --zrange: outside the range instead of inside");
    app.add_flag("--invert", invert, "Apply the flag options to the samples NOT selected");
    deeptools::addCommonOptions(app, common);

    return deeptools::runTool(app, argc, argv, &common, [&] {
        const bool flagOps = setMatte || clearMatte || setHard || clearHard;
        if (!flagOps && (!selectId.empty() || invert))
            throw deep::Error(
                "--select-id and --invert choose samples for a flag option; none given");
        if (!flagOps && !premult && !unpremult && crop.empty() && zrange.empty())
            throw deep::Error("nothing to do: give at least one edit (see --help)");
        if (outside && zrange.empty()) throw deep::Error("--outside needs --zrange");
        deeptools::checkOutput(output, {input}, common.force);

        deep::SampleSelection sel;
        if (!selectId.empty()) {
            const std::size_t eq = selectId.rfind('=');
            if (eq == std::string::npos || eq == 0)
                throw deep::Error("--select-id: expected CHANNEL=VALUE");
            sel.idChannel = selectId.substr(0, eq);
            const double v = numbers(selectId.substr(eq + 1), 1, "--select-id")[0];
            if (v != std::floor(v)) throw deep::Error("--select-id: the value must be an integer");
            sel.idValue = std::int64_t(v);
        }
        float near = 0, far = 0;
        if (!zrange.empty()) {
            const auto z = numbers(zrange, 2, "--zrange");
            near = float(z[0]);
            far = float(z[1]);
        }
        // Streamed: every edit is per pixel, so blocks of rows go through one at a time.
        deep::DeepRowReader reader(input, deeptools::readOptions(part, common.threads));
        deep::Box2i window = reader.dataWindow();
        deep::Box2i box;
        if (!crop.empty()) {
            const auto b = numbers(crop, 4, "--crop");
            for (double v : b)
                if (v != std::floor(v))
                    throw deep::Error("--crop: pixel coordinates must be integers");
            box = deep::Box2i({int(b[0]), int(b[1])}, {int(b[2]), int(b[3])});
            const deep::Box2i& dw = reader.dataWindow();
            window = deep::Box2i({std::max(box.min.x, dw.min.x), std::max(box.min.y, dw.min.y)},
                                 {std::min(box.max.x, dw.max.x), std::min(box.max.y, dw.max.y)});
            if (window.isEmpty()) // cropBox names the box and the window
                try {
                    deep::cropBox(deep::DeepImage(dw, {}), box);
                } catch (const deep::Error& e) {
                    throw deep::Error(input + ": " + e.what());
                }
        }
        if (!zrange.empty() && flagOps) {
            sel.useDepth = true;
            sel.near = near;
            sel.far = far;
            sel.depthOutside = outside;
        }
        sel.invert = invert;
        const deep::BlockEdit edit = [&](deep::DeepImage& block, deep::DeepImage& result) {
            deep::DeepImage* image = &block;
            if (!crop.empty()) {
                result = deep::cropBox(block, box);
                image = &result;
            }
            if (!zrange.empty() && !flagOps) {
                result = deep::cropDepth(*image, near, far, {outside, 0});
                image = &result;
            }
            if (setMatte || clearMatte) deep::setMatte(*image, setMatte, {sel, 0});
            if (setHard || clearHard) deep::setHardSurface(*image, setHard, {sel, 0});
            if (premult) deep::premultiplyCoverage(*image, {0, {}});
            if (unpremult) deep::unpremultiplyCoverage(*image, {0, {}});
        };

        deep::WriteOptions wo;
        wo.threads = common.threads;
        deep::StreamOptions so;
        so.threads = common.threads;
        so.countValues = true;
        deeptools::writeAtomically(output, [&](const std::string& temp) {
            const deep::StreamReport report =
                deep::editFile(reader, temp, window, window, edit, wo, so);
            deeptools::warnHostileValues("exrdeepedit", input, report.values[0],
                                         "carried through as they are (docs/robustness.md)");
        });
        return 0;
    });
}
