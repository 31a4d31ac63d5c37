// Edits: crop (by box, by depth), sample selections, flag edits, coverage premultiplication.
// crop returns a new image; the flag and coverage edits change values in place (they never
// change an image's shape, so every view stays valid) and return what they changed.
#include "bindings.h"
#include "numpy_views.h"

#include <deep/coverage.h>
#include <deep/crop.h>
#include <deep/flag_edit.h>
#include <deep/flags.h>
#include <deep/mask.h>
#include <deep/selection.h>

#include <optional>

#include <pybind11/stl.h>

namespace pydeep {

namespace {

deep::SampleSelection selectionArg(py::handle value) {
    return toOptions<deep::SampleSelection>(value, "selection");
}

ImagePtr crop(const ImagePtr& image, py::object box, py::object depth, bool keepOutside,
              int threads) {
    if (box.is_none() && depth.is_none()) argError("box", "give a box, a depth range or both");
    std::optional<deep::Box2i> b;
    if (!box.is_none()) b = toBox(box, "box");
    float near = 0, far = 0;
    if (!depth.is_none()) {
        try {
            const auto d = depth.cast<std::pair<float, float>>();
            near = d.first, far = d.second;
        } catch (const py::cast_error&) {
            argError("depth", "expected (near, far)");
        }
    }
    py::gil_scoped_release release;
    ImagePtr out =
        b ? std::make_shared<deep::DeepImage>(deep::cropBox(*image, *b, {threads, {}})) : image;
    if (!depth.is_none())
        out = std::make_shared<deep::DeepImage>(
            deep::cropDepth(*out, near, far, deep::CropDepthOptions{keepOutside, threads}));
    return out;
}

py::array select(const ImagePtr& image, py::object selection) {
    const deep::SampleSelection s = selectionArg(selection);
    const std::size_t n = image->sampleCount();
    py::array_t<bool> out({py::ssize_t(n)});
    bool* o = out.mutable_data();
    {
        py::gil_scoped_release release;
        const deep::SampleSelector selector(*image, s);
        for (std::size_t i = 0; i < n; ++i) o[i] = selector(i);
    }
    return std::move(out);
}

} // namespace

void bindEdit(py::module_& m) {
    m.attr("FLAG_HARD_SURFACE") = deep::kFlagHardSurface;
    m.attr("FLAG_MATTE") = deep::kFlagMatte;
    m.attr("FLAG_ADDITIVE") = deep::kFlagAdditive;
    m.attr("FLAG_PARTIAL_COUNT_MASK") = deep::kFlagPartialCountMask;
    m.attr("FLAG_PARTIAL_COUNT_SHIFT") = deep::kFlagPartialCountShift;
    m.attr("MASK_FULL") = deep::kMaskFull;

    py::class_<deep::SampleSelection>(
        m, "SampleSelection",
        "Which samples an edit applies to (C++ deep::SampleSelection). The default selects every "
        "sample; the id and depth criteria combine with AND, then `invert` complements.")
        .def(py::init([](const std::string& idChannel, std::int64_t idValue, bool useDepth,
                         float near, float far, bool depthOutside, bool invert) {
                 deep::SampleSelection s;
                 s.idChannel = idChannel;
                 s.idValue = idValue;
                 s.useDepth = useDepth;
                 s.near = near;
                 s.far = far;
                 s.depthOutside = depthOutside;
                 s.invert = invert;
                 return s;
             }),
             py::kw_only(), py::arg("id_channel") = "", py::arg("id_value") = 0,
             py::arg("use_depth") = false, py::arg("near") = 0.0f, py::arg("far") = 0.0f,
             py::arg("depth_outside") = false, py::arg("invert") = false)
        .def_static("all", &deep::SampleSelection::all)
        .def_static("by_id", &deep::SampleSelection::byId, py::arg("channel"), py::arg("value"),
                    "Samples whose value in `channel` equals `value` (uint channels exactly, "
                    "float channels rounded to the nearest integer).")
        .def_static("by_depth", &deep::SampleSelection::byDepth, py::arg("near"), py::arg("far"),
                    py::arg("outside") = false,
                    "Samples inside [near, far] (crop's rule: a volume by a part of positive "
                    "length), or outside it.")
        .def_readwrite("id_channel", &deep::SampleSelection::idChannel)
        .def_readwrite("id_value", &deep::SampleSelection::idValue)
        .def_readwrite("use_depth", &deep::SampleSelection::useDepth)
        .def_readwrite("near", &deep::SampleSelection::near)
        .def_readwrite("far", &deep::SampleSelection::far)
        .def_readwrite("depth_outside", &deep::SampleSelection::depthOutside)
        .def_readwrite("invert", &deep::SampleSelection::invert)
        .def("__repr__", [](const deep::SampleSelection& s) {
            auto f = [](float v) { return py::repr(py::float_(v)).cast<std::string>(); };
            return "SampleSelection(id_channel='" + s.idChannel +
                   "', id_value=" + std::to_string(s.idValue) +
                   ", use_depth=" + (s.useDepth ? "True" : "False") + ", near=" + f(s.near) +
                   ", far=" + f(s.far) + ", depth_outside=" + (s.depthOutside ? "True" : "False") +
                   ", invert=" + (s.invert ? "True" : "False") + ")";
        });

    m.def("select", &select, py::arg("image"), py::arg("selection") = py::none(),
          "The samples a SampleSelection (or a dict of its fields) chooses, as a bool array over "
          "the image's samples. Raises Error for a missing id channel or a bad depth range.");

    m.def("crop", &crop, py::arg("image"), py::arg("box") = py::none(), py::kw_only(),
          py::arg("depth") = py::none(), py::arg("keep_outside") = false, py::arg("threads") = 0,
          "A new image cropped by a pixel box (inclusive: the data window becomes its "
          "intersection with the box) and/or a depth range depth=(near, far) (volumes straddling "
          "an end are split; keep_outside keeps the samples outside the range instead). With "
          "both, the box first (exrdeepedit --crop, --zrange, --outside). Runs without the GIL.");

    m.def(
        "set_flags",
        [](const ImagePtr& image, deep::Flags bits, bool on, py::object selection, int threads) {
            const deep::SampleSelection s = selectionArg(selection);
            py::gil_scoped_release release;
            return deep::setFlagBits(*image, bits, on, {s, threads});
        },
        py::arg("image"), py::arg("bits"), py::arg("on") = true, py::kw_only(),
        py::arg("selection") = py::none(), py::arg("threads") = 0,
        "Sets (on) or clears the flag `bits` of the selected samples, in place; returns how "
        "many samples the selection chose. Setting a flag on a legacy image makes it write mask "
        "and flag channels.");
    m.def(
        "set_matte",
        [](const ImagePtr& image, bool matte, py::object selection, int threads) {
            const deep::SampleSelection s = selectionArg(selection);
            py::gil_scoped_release release;
            return deep::setMatte(*image, matte, {s, threads});
        },
        py::arg("image"), py::arg("matte") = true, py::kw_only(), py::arg("selection") = py::none(),
        py::arg("threads") = 0,
        "Marks the selected samples matte (flag 0x02: hold out, emit nothing), or clears the "
        "mark, in place (exrdeepedit --set-matte/--clear-matte); returns the count selected.");
    m.def(
        "set_hard_surface",
        [](const ImagePtr& image, bool hard, py::object selection, int threads) {
            const deep::SampleSelection s = selectionArg(selection);
            py::gil_scoped_release release;
            return deep::setHardSurface(*image, hard, {s, threads});
        },
        py::arg("image"), py::arg("hard") = true, py::kw_only(), py::arg("selection") = py::none(),
        py::arg("threads") = 0,
        "Marks the selected samples hard surface (flag 0x01: linear alpha through [z, zback]) "
        "or volumetric, in place; returns the count selected.");
    m.def(
        "premultiply_coverage",
        [](const ImagePtr& image, int threads) {
            py::gil_scoped_release release;
            deep::premultiplyCoverage(*image, {threads, {}});
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0,
        "Multiplies every colour and alpha value of each sample by its mask coverage, in place "
        "(for readers that ignore masks).");
    m.def(
        "unpremultiply_coverage",
        [](const ImagePtr& image, int threads) {
            py::gil_scoped_release release;
            deep::unpremultiplyCoverage(*image, {threads, {}});
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0,
        "Divides every colour and alpha value of each sample by its mask coverage, in place.");
}

} // namespace pydeep
