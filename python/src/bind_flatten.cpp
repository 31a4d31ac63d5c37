// flatten and flatten_difference, with their stats.
#include "bindings.h"
#include "long_call.h"
#include "stats_class.h"

#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>
#include <deep/pixel_filter.h>

namespace pydeep {

namespace {

py::object flatten(const ImagePtr& image, const std::string& mode, int steps,
                   const std::string& filter, float filterWidth, py::object channels, bool depth,
                   bool legacy, int threads, py::object limits, py::object progress,
                   bool returnStats) {
    deep::FlattenOptions o;
    o.mode = choose<deep::FlattenMode>(
        "mode", mode,
        {{"analytic", deep::FlattenMode::Analytic}, {"numeric", deep::FlattenMode::Numeric}});
    if (steps < 1) argError("steps", "at least 1 slice per depth interval");
    o.steps = steps;
    o.filter = choose<deep::PixelFilter>("filter", filter,
                                         {{"box", deep::PixelFilter::Box},
                                          {"gaussian", deep::PixelFilter::Gaussian},
                                          {"blackman-harris", deep::PixelFilter::BlackmanHarris},
                                          {"mitchell", deep::PixelFilter::Mitchell}});
    if (!(filterWidth >= 0.0f)) argError("filter_width", "a diameter in pixels >= 0 (0 = default)");
    o.filterWidth = filterWidth;
    if (!channels.is_none()) {
        if (py::isinstance<py::str>(channels)) argError("channels", "expected a list of names");
        o.channels = channels.cast<std::vector<std::string>>();
    }
    o.depth = depth;
    o.legacy = legacy;
    o.threads = threads;
    o.limits = toOptions<deep::WorkLimits>(limits, "limits");
    deep::FlattenStats stats;
    const FlatPtr flat = runLong<FlatPtr>(progress, [&](const ProgressHook& hook) {
        deep::FlattenOptions run = o;
        run.progress = hook;
        return std::make_shared<deep::FlatImage>(
            deep::flatten(*image, run, returnStats ? &stats : nullptr));
    });
    if (returnStats) return py::make_tuple(flat, stats);
    return py::cast(flat);
}

} // namespace

void bindFlatten(py::module_& m) {
    StatsClass<deep::FlattenStats>(m, "FlattenStats",
                                   "What flattening had to repair (C++ deep::FlattenStats).")
        .field("samples", &deep::FlattenStats::samples, "samples read")
        .field("non_finite_values", &deep::FlattenStats::nonFiniteValues,
               "NaN or infinite colour/alpha values, treated as 0")
        .field("alpha_clamped", &deep::FlattenStats::alphaClamped, "alpha outside [0, 1], clamped")
        .field("bad_depths", &deep::FlattenStats::badDepths,
               "NaN depth or a front at -inf (dropped), zback < z (swapped), infinite zback")
        .finish();

    StatsClass<deep::FlattenDifference>(m, "FlattenDifference",
                                        "How far apart two deep images are once flattened "
                                        "(C++ deep::FlattenDifference).")
        .field("max", &deep::FlattenDifference::max)
        .field("mean", &deep::FlattenDifference::mean)
        .field("p99", &deep::FlattenDifference::p99)
        .field("pixels", &deep::FlattenDifference::pixels)
        .field("differing_pixels", &deep::FlattenDifference::differingPixels)
        .field("channels", &deep::FlattenDifference::channels)
        .finish();

    m.def("flatten", &flatten, py::arg("image"), py::kw_only(), py::arg("mode") = "analytic",
          py::arg("steps") = 4, py::arg("filter") = "box", py::arg("filter_width") = 0.0f,
          py::arg("channels") = py::none(), py::arg("depth") = true, py::arg("legacy") = false,
          py::arg("threads") = 0, py::arg("limits") = py::none(), py::arg("progress") = py::none(),
          py::arg("return_stats") = false,
          "Flattens a deep image per subpixel (exact overlaps, masks, mattes) to a FlatImage.\n\n"
          "mode: 'analytic' (exact, default) or 'numeric' (`steps` slices per depth interval, "
          "OpenDCX's way). filter: 'box', 'gaussian', 'blackman-harris' or 'mitchell'; "
          "filter_width: its diameter in pixels (0 = the filter's default). channels: names to "
          "output, in order (default every colour and alpha channel). depth: add a 'Z' channel "
          "(front depth of the nearest visible sample, +inf where none). legacy: ignore masks "
          "and flags (OpenEXR 2.0's flatten, for comparisons). threads: 0 = all cores; the bits "
          "do not depend on it. limits: WorkLimits (or a dict) bounding one pixel's work. "
          "return_stats: return (FlatImage, FlattenStats) (without it, values the flatten "
          "sanitised are reported as a warning on stderr). " PYDEEP_PROGRESS_DOC);

    m.def(
        "flatten_difference",
        [](const ImagePtr& a, const ImagePtr& b, py::object channels, int threads) {
            std::vector<std::string> names;
            if (!channels.is_none()) names = channels.cast<std::vector<std::string>>();
            py::gil_scoped_release release;
            return deep::flattenDifference(*a, *b, {names, threads});
        },
        py::arg("a"), py::arg("b"), py::kw_only(), py::arg("channels") = py::none(),
        py::arg("threads") = 0,
        "Flattens both images (analytic, box, no depth) and compares them pixel by pixel over "
        "`channels` (default every colour and alpha channel of a): FlattenDifference.");
}

} // namespace pydeep
