// Between flat and deep: deepen (a flat image to one sample a pixel) and recolor (a flat
// beauty's colour onto deep samples), with their stats.
#include "bindings.h"
#include "stats_class.h"

#include <deep/deepen.h>
#include <deep/recolor.h>

namespace pydeep {

void bindDeepenRecolor(py::module_& m) {
    StatsClass<deep::DeepenStats>(m, "DeepenStats", "What deepen did (C++ deep::DeepenStats).")
        .field("samples", &deep::DeepenStats::samples, "pixels that became a sample")
        .field("empty_pixels", &deep::DeepenStats::emptyPixels, "all-zero pixels, no sample")
        .field("nan_depths", &deep::DeepenStats::nanDepths, "pixels dropped for a NaN depth")
        .finish();
    StatsClass<deep::RecolorStats>(m, "RecolorStats",
                                   "What recolor could not do (C++ deep::RecolorStats).")
        .field("lost_pixels", &deep::RecolorStats::lostPixels,
               "beauty colour where no deep sample shows (not placed)")
        .field("unreached_alpha", &deep::RecolorStats::unreachedAlpha,
               "target_alpha: pixels left more than 1e-6 from the target")
        .finish();

    const deep::DeepenOptions d;
    m.def(
        "deepen",
        [](const FlatPtr& flat, const std::string& zChannel, bool constantDepth, float depth,
           bool premultiplied, bool fullMask, bool hardSurface, int threads,
           bool returnStats) -> py::object {
            deep::DeepenOptions o;
            o.zChannel = zChannel;
            o.constantDepth = constantDepth;
            o.depth = depth;
            o.premultiplied = premultiplied;
            o.fullMask = fullMask;
            o.hardSurface = hardSurface;
            o.threads = threads;
            deep::DeepenStats stats;
            ImagePtr out;
            {
                py::gil_scoped_release release;
                out = std::make_shared<deep::DeepImage>(deep::deepen(*flat, o, &stats));
            }
            if (returnStats) return py::make_tuple(out, stats);
            return py::cast(out);
        },
        py::arg("flat"), py::kw_only(), py::arg("z_channel") = d.zChannel,
        py::arg("constant_depth") = d.constantDepth, py::arg("depth") = d.depth,
        py::arg("premultiplied") = d.premultiplied, py::arg("full_mask") = d.fullMask,
        py::arg("hard_surface") = d.hardSurface, py::arg("threads") = 0,
        py::arg("return_stats") = false,
        "A deep image of one point sample a pixel from a FlatImage (exrdeepen). Depth from "
        "z_channel (default 'Z' when the image has one), else the constant `depth` (always with "
        "constant_depth). premultiplied=False multiplies colour by alpha first. full_mask: "
        "samples get the full mask instead of 0; hard_surface: the 0x01 flag. All-zero pixels "
        "and NaN depths get no sample. return_stats: (image, DeepenStats).");

    m.def(
        "recolor",
        [](const ImagePtr& image, const FlatPtr& beauty, bool targetAlpha,
           const std::string& distribution, int threads, py::object limits,
           bool returnStats) -> py::object {
            deep::RecolorOptions o;
            o.targetAlpha = targetAlpha;
            o.distribution =
                choose<deep::RecolorDistribution>("distribution", distribution,
                                                  {{"alpha", deep::RecolorDistribution::Alpha},
                                                   {"color", deep::RecolorDistribution::Color}});
            o.threads = threads;
            o.limits = toOptions<deep::WorkLimits>(limits, "limits");
            deep::RecolorStats stats;
            ImagePtr out;
            {
                py::gil_scoped_release release;
                out = std::make_shared<deep::DeepImage>(deep::recolor(*image, *beauty, o, &stats));
            }
            if (returnStats) return py::make_tuple(out, stats);
            return py::cast(out);
        },
        py::arg("image"), py::arg("beauty"), py::kw_only(), py::arg("target_alpha") = false,
        py::arg("distribution") = "alpha", py::arg("threads") = 0, py::arg("limits") = py::none(),
        py::arg("return_stats") = false,
        "The deep image with a flat beauty's colour (FlatImage, channels by name) put onto its "
        "samples so that it flattens to the beauty (exrdeeprecolor). distribution: 'alpha' "
        "(DeepRecolor: shared by alpha contribution) or 'color' (relative colours kept). "
        "target_alpha: also rescale alphas to the beauty's. limits: WorkLimits (or a dict) "
        "bounding one pixel's work. return_stats: (image, RecolorStats).");
}

} // namespace pydeep
