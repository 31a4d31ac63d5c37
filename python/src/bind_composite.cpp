// Compositing deep images: merge (with matte inputs), holdout, tidy.
#include "bindings.h"
#include "long_call.h"
#include "stats_class.h"

#include <deep/flag_edit.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include <pybind11/stl.h>

namespace pydeep {

namespace {

std::vector<ImagePtr> imageList(py::handle value, const char* arg) {
    if (value.is_none()) return {};
    if (py::isinstance<deep::DeepImage>(value))
        argError(arg, "expected a list of DeepImage, got one DeepImage");
    std::vector<ImagePtr> out;
    for (py::handle item : py::iter(value)) {
        if (!py::isinstance<deep::DeepImage>(item))
            argError(arg, "expected DeepImage items, got " +
                              py::repr(py::type::of(item)).cast<std::string>());
        out.push_back(item.cast<ImagePtr>());
    }
    return out;
}

ImagePtr merge(py::object images, py::object mattes, bool tidy, int threads, py::object limits,
               py::object progress) {
    const std::vector<ImagePtr> plain = imageList(images, "images");
    const std::vector<ImagePtr> held = imageList(mattes, "mattes");
    if (plain.empty() && held.empty()) argError("images", "nothing to merge");
    deep::MergeOptions o;
    o.tidy = tidy;
    o.threads = threads;
    o.limits = toOptions<deep::WorkLimits>(limits, "limits");
    return runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
        // A matte input is marked matte in a copy first, as exrdeepmerge --matte does.
        std::vector<deep::DeepImage> matteCopies;
        matteCopies.reserve(held.size());
        for (const ImagePtr& im : held) {
            matteCopies.push_back(*im);
            deep::setMatte(matteCopies.back(), true, {{}, threads});
        }
        std::vector<const deep::DeepImage*> inputs;
        for (const ImagePtr& im : plain) inputs.push_back(im.get());
        for (const deep::DeepImage& im : matteCopies) inputs.push_back(&im);
        deep::MergeOptions run = o;
        run.progress = hook;
        return std::make_shared<deep::DeepImage>(deep::merge(inputs, run));
    });
}

} // namespace

void bindComposite(py::module_& m) {
    StatsClass<deep::TidyStats>(m, "TidyStats", "What tidy repaired and did (C++ deep::TidyStats).")
        .field("dropped_samples", &deep::TidyStats::droppedSamples, "NaN depth, or a front at -inf")
        .field("swapped_depths", &deep::TidyStats::swappedDepths, "zback < z")
        .field("endless_volumes", &deep::TidyStats::endlessVolumes,
               "infinite zback behind a finite z: made a point at z")
        .field("non_finite_values", &deep::TidyStats::nonFiniteValues)
        .field("alpha_clamped", &deep::TidyStats::alphaClamped)
        .field("splits", &deep::TidyStats::splits, "extra pieces created by cutting")
        .field("merges", &deep::TidyStats::merges, "samples merged away")
        .computed("repaired", &deep::TidyStats::repaired)
        .finish();

    m.def("merge", &merge, py::arg("images"), py::kw_only(), py::arg("mattes") = py::none(),
          py::arg("tidy") = false, py::arg("threads") = 0, py::arg("limits") = py::none(),
          py::arg("progress") = py::none(),
          "Merges deep images (every sample of every input, sorted by a total order: any input "
          "order gives the same bits), as exrdeepmerge.\n\n"
          "images: a list of DeepImage. mattes: more inputs, each marked matte (in a copy) "
          "before the merge, so that it holds out what lies behind it and shows nothing (the "
          "inputs are taken in the order images then mattes; header attributes come from the "
          "first). tidy: make the result tidy (overlaps split, coincident samples combined). "
          "limits: WorkLimits for the tidy step. " PYDEEP_PROGRESS_DOC);

    m.def(
        "holdout",
        [](const ImagePtr& src, const ImagePtr& holdout, int threads, py::object limits,
           py::object progress, const std::string& method) {
            deep::HoldoutOptions o;
            if (method == "average")
                o.method = deep::HoldoutMethod::Averaged;
            else if (method == "front")
                o.method = deep::HoldoutMethod::AtFront;
            else if (method != "exact")
                throw py::value_error("method: 'exact', 'average' or 'front', not '" + method + "'");
            o.threads = threads;
            o.limits = toOptions<deep::WorkLimits>(limits, "limits");
            return runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
                deep::HoldoutOptions run = o;
                run.progress = hook;
                return std::make_shared<deep::DeepImage>(deep::holdout(*src, *holdout, run));
            });
        },
        py::arg("image"), py::arg("holdout"), py::kw_only(), py::arg("threads") = 0,
        py::arg("limits") = py::none(), py::arg("progress") = py::none(),
        py::arg("method") = "exact",
        "Bakes the holdout's occlusion into `image` exactly, per subpixel (exrdeepholdout): the "
        "result holds no holdout samples and flattens like merge([image], mattes=[holdout]). "
        "The holdout's alpha comes from its 'A' channel. method: 'exact' (default), or the "
        "faster approximations 'average' and 'front' (samples scaled whole, no cuts; "
        "docs/compositing.md). " PYDEEP_PROGRESS_DOC);

    m.def(
        "tidy",
        [](const ImagePtr& image, int threads, py::object limits, py::object progress,
           bool returnStats) -> py::object {
            const deep::WorkLimits l = toOptions<deep::WorkLimits>(limits, "limits");
            deep::TidyStats stats;
            const ImagePtr out = runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
                return std::make_shared<deep::DeepImage>(deep::tidy(
                    *image, deep::TidyOptions{threads, l, hook}, returnStats ? &stats : nullptr));
            });
            if (returnStats) return py::make_tuple(out, stats);
            return py::cast(out);
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0, py::arg("limits") = py::none(),
        py::arg("progress") = py::none(), py::arg("return_stats") = false,
        "The tidy form of the image: partial overlaps split, mergeable coincident samples "
        "combined, sorted (OpenEXR's tidy state, respecting masks). return_stats: return "
        "(image, TidyStats) (without it, repairs are reported as a warning on "
        "stderr). " PYDEEP_PROGRESS_DOC);
}

} // namespace pydeep
