// collapse: samples clustered into fewer, returning the image and its CollapseStats.
#include "bindings.h"
#include "long_call.h"
#include "stats_class.h"

#include <deep/collapse.h>

#include <pybind11/stl.h>

#include <optional>

namespace pydeep {

namespace {

/// Keyword values left at `...` keep the preset's value.
bool given(const py::object& v) {
    return !v.is(py::ellipsis());
}

template <class T>
T as(const py::object& v, const char* arg, const char* what) {
    try {
        return v.cast<T>();
    } catch (const py::cast_error&) {
        throw py::type_error(std::string(arg) + ": expected " + what + ", got " +
                             py::repr(v).cast<std::string>());
    }
}

/// A tolerance: a float, or None for "absent" (the key does not separate hits).
void setTolerance(const py::object& v, std::optional<float>& field, const char* arg) {
    if (!given(v)) return;
    if (v.is_none())
        field.reset();
    else
        field = as<float>(v, arg, "a float or None");
}

py::tuple collapse(const ImagePtr& image, const std::string& preset, py::object depthTolerance,
                   py::object depthRelative, py::object byId, py::object normalTolerance,
                   py::object colorTolerance, py::object alphaTolerance, py::object maxSamples,
                   py::object idChannel, py::object normalChannels, int threads, py::object limits,
                   py::object progress) {
    deep::CollapseOptions o =
        choose<bool>("preset", preset, {{"exact", false}, {"recommended", true}})
            ? deep::CollapseOptions::recommended()
            : deep::CollapseOptions::exact();
    setTolerance(depthTolerance, o.depthTolerance, "depth_tolerance");
    setTolerance(normalTolerance, o.normalTolerance, "normal_tolerance");
    setTolerance(colorTolerance, o.colorTolerance, "color_tolerance");
    setTolerance(alphaTolerance, o.alphaTolerance, "alpha_tolerance");
    if (given(depthRelative)) o.depthRelative = as<bool>(depthRelative, "depth_relative", "a bool");
    if (given(byId)) o.byId = as<bool>(byId, "by_id", "a bool");
    if (given(maxSamples)) {
        o.maxSamples = as<int>(maxSamples, "max_samples", "an int");
        if (o.maxSamples < 0) argError("max_samples", "K >= 0 (0 = no limit)");
    }
    if (given(idChannel)) o.idChannel = as<std::string>(idChannel, "id_channel", "a str");
    if (given(normalChannels)) {
        const auto n =
            as<std::vector<std::string>>(normalChannels, "normal_channels", "three channel names");
        if (n.size() != 3) argError("normal_channels", "expected three channel names");
        o.normalChannels = {n[0], n[1], n[2]};
    }
    o.threads = threads;
    o.limits = toOptions<deep::WorkLimits>(limits, "limits");
    deep::CollapseStats stats;
    const ImagePtr out = runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
        deep::CollapseOptions run = o;
        run.progress = hook;
        return std::make_shared<deep::DeepImage>(deep::collapse(*image, run, &stats));
    });
    return py::make_tuple(out, stats);
}

} // namespace

void bindCollapse(py::module_& m) {
    StatsClass<deep::CollapseStats>(m, "CollapseStats",
                                    "What collapse did (C++ deep::CollapseStats).")
        .field("input_samples", &deep::CollapseStats::inputSamples)
        .field("output_samples", &deep::CollapseStats::outputSamples)
        .field("copied_samples", &deep::CollapseStats::copiedSamples,
               "additive or invalid samples, copied unchanged")
        .field("layering_repairs", &deep::CollapseStats::layeringRepairs)
        .field("limit_merges", &deep::CollapseStats::limitMerges,
               "merges made to honour max_samples")
        .field("pixels_over_limit", &deep::CollapseStats::pixelsOverLimit)
        .field("max_merge_cost", &deep::CollapseStats::maxMergeCost,
               "largest per-pixel sum of measured merge costs (bounds the flattened change)")
        .finish();

    const py::object keep = py::ellipsis();
    m.def("collapse", &collapse, py::arg("image"), py::kw_only(), py::arg("preset") = "exact",
          py::arg("depth_tolerance") = keep, py::arg("depth_relative") = keep,
          py::arg("by_id") = keep, py::arg("normal_tolerance") = keep,
          py::arg("color_tolerance") = keep, py::arg("alpha_tolerance") = keep,
          py::arg("max_samples") = keep, py::arg("id_channel") = keep,
          py::arg("normal_channels") = keep, py::arg("threads") = 0, py::arg("limits") = py::none(),
          py::arg("progress") = py::none(),
          "Clusters the samples of every pixel and makes each cluster one sample "
          "(exrdeepcollapse). Returns (image, CollapseStats).\n\n"
          "preset: 'exact' (flatten(collapse(x)) == flatten(x): depth, colour and alpha "
          "tolerance 0) or 'recommended' (depth within 1% relative, alpha 0.01, colour averaged, "
          "at most 16 samples). Every other keyword left at ... keeps the preset's value; a "
          "tolerance of None is absent (that key does not separate samples). depth_tolerance "
          "(with depth_relative: times the depth), normal_tolerance (degrees, from "
          "normal_channels), color_tolerance, alpha_tolerance, by_id (equal values of "
          "id_channel), max_samples: K, at most K samples a pixel (0 = no limit). limits: "
          "WorkLimits (or a dict) bounding one pixel's work (Error naming the "
          "pixel). " PYDEEP_PROGRESS_DOC);
}

} // namespace pydeep
