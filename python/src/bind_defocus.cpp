// Thin-lens defocus: DefocusCamera (with Aperture), defocus, DefocusStats.
#include "bindings.h"
#include "long_call.h"
#include "stats_class.h"

#include <deep/defocus.h>

#include <pybind11/stl.h>

namespace pydeep {

void bindDefocus(py::module_& m) {
    py::class_<deep::Aperture>(m, "Aperture", "The lens aperture: a disk (blades 0) or a polygon.")
        .def(py::init([](int blades, double rotation) {
                 return deep::Aperture{blades, rotation};
             }),
             py::arg("blades") = 0, py::arg("rotation_degrees") = 0.0)
        .def_readwrite("blades", &deep::Aperture::blades, "0 = disk; 3..64 = polygon")
        .def_readwrite("rotation_degrees", &deep::Aperture::rotationDegrees,
                       "polygon rotation, counter-clockwise on screen")
        .def("__repr__", [](const deep::Aperture& a) {
            return "Aperture(blades=" + std::to_string(a.blades) + ", rotation_degrees=" +
                   py::repr(py::float_(a.rotationDegrees)).cast<std::string>() + ")";
        });

    const deep::DefocusCamera dc;
    py::class_<deep::DefocusCamera>(m, "DefocusCamera",
                                    "The thin-lens camera defocus() simulates (C++ "
                                    "deep::DefocusCamera); units are in the names.")
        .def(py::init([](double f, double n, double focus, double filmback, int width, double unit,
                         int blades, double rotation) {
                 deep::DefocusCamera c;
                 c.focalLengthMm = f;
                 c.fStop = n;
                 c.focusDistance = focus;
                 c.filmbackWidthMm = filmback;
                 c.imageWidthPx = width;
                 c.sceneUnitMetres = unit;
                 c.aperture = {blades, rotation};
                 return c;
             }),
             py::arg("focal_length_mm") = dc.focalLengthMm, py::arg("f_stop") = dc.fStop,
             py::arg("focus_distance") = dc.focusDistance,
             py::arg("filmback_width_mm") = dc.filmbackWidthMm,
             py::arg("image_width_px") = dc.imageWidthPx,
             py::arg("scene_unit_metres") = dc.sceneUnitMetres, py::arg("blades") = 0,
             py::arg("rotation_degrees") = 0.0,
             "image_width_px 0: defocus() uses the image's display window width.")
        .def_static(
            "from_header",
            [](const ImagePtr& image, py::object defaults) {
                const deep::DefocusCamera d = toOptions<deep::DefocusCamera>(defaults, "defaults");
                std::vector<std::string> used;
                deep::DefocusCamera c = deep::defocusCameraFromHeader(image->header(), d, &used);
                return py::make_tuple(c, used);
            },
            py::arg("image"), py::arg("defaults") = py::none(),
            "The camera the image's header describes (focus, aperture, effectiveFocalLength, "
            "sensorOverallDimensions), values from `defaults` where it has none: (camera, names "
            "of the attributes used).")
        .def_readwrite("focal_length_mm", &deep::DefocusCamera::focalLengthMm)
        .def_readwrite("f_stop", &deep::DefocusCamera::fStop)
        .def_readwrite("focus_distance", &deep::DefocusCamera::focusDistance,
                       "depth of the plane in focus, scene units (like Z)")
        .def_readwrite("filmback_width_mm", &deep::DefocusCamera::filmbackWidthMm)
        .def_readwrite("image_width_px", &deep::DefocusCamera::imageWidthPx)
        .def_readwrite("scene_unit_metres", &deep::DefocusCamera::sceneUnitMetres)
        .def_readwrite("aperture", &deep::DefocusCamera::aperture)
        .def("lens_radius", &deep::DefocusCamera::lensRadius)
        .def("pixels_per_unit", &deep::DefocusCamera::pixelsPerUnit)
        .def("coc_scale_pixels", &deep::DefocusCamera::cocScalePixels, py::arg("depth"))
        .def("coc_radius_pixels", &deep::DefocusCamera::cocRadiusPixels, py::arg("depth"))
        .def("validate", &deep::DefocusCamera::validate, "Raises Error naming the first bad value.")
        .def("__repr__", [](const deep::DefocusCamera& c) {
            auto f = [](double v) { return py::repr(py::float_(v)).cast<std::string>(); };
            return "DefocusCamera(focal_length_mm=" + f(c.focalLengthMm) +
                   ", f_stop=" + f(c.fStop) + ", focus_distance=" + f(c.focusDistance) +
                   ", filmback_width_mm=" + f(c.filmbackWidthMm) +
                   ", image_width_px=" + std::to_string(c.imageWidthPx) +
                   ", scene_unit_metres=" + f(c.sceneUnitMetres) +
                   ", blades=" + std::to_string(c.aperture.blades) +
                   ", rotation_degrees=" + f(c.aperture.rotationDegrees) + ")";
        });

    StatsClass<deep::DefocusStats>(m, "DefocusStats", "What defocus did (C++ deep::DefocusStats).")
        .field("input_samples", &deep::DefocusStats::inputSamples)
        .field("output_samples", &deep::DefocusStats::outputSamples)
        .field("locked_samples", &deep::DefocusStats::lockedSamples,
               "input samples composited into stacks first")
        .field("volume_pieces", &deep::DefocusStats::volumePieces,
               "samples thick volume samples became, cut into slices of blur")
        .field("in_focus_samples", &deep::DefocusStats::inFocusSamples)
        .field("clamped_samples", &deep::DefocusStats::clampedSamples,
               "circle of confusion above max_radius_px, clamped")
        .field("invalid_depth_samples", &deep::DefocusStats::invalidDepthSamples)
        .field("sanitised_values", &deep::DefocusStats::sanitisedValues)
        .field("max_coc_px", &deep::DefocusStats::maxCocPx)
        .field("seconds", &deep::DefocusStats::seconds)
        .finish();

    const deep::DefocusOptions d;
    m.def(
        "defocus",
        [](const ImagePtr& image, py::object camera, const std::string& method, int quality,
           float maxRadius, float depthTolerance, float stackTolerance, float valueTolerance,
           float volumeSlice, float volumeSliceRatio, const std::string& idChannel,
           bool extendBorders, int threads, py::object progress, bool returnStats) -> py::object {
            if (camera.is_none()) argError("camera", "a DefocusCamera (or a dict of its fields)");
            const deep::DefocusCamera cam = toOptions<deep::DefocusCamera>(camera, "camera");
            deep::DefocusOptions o;
            o.method = choose<deep::DefocusMethod>("method", method,
                                                   {{"scatter", deep::DefocusMethod::Scatter},
                                                    {"gather", deep::DefocusMethod::Gather}});
            o.quality = quality;
            o.maxRadiusPx = maxRadius;
            o.depthTolerance = depthTolerance;
            o.stackTolerancePx = stackTolerance;
            o.valueTolerance = valueTolerance;
            o.volumeSlicePx = volumeSlice;
            o.volumeSliceRatio = volumeSliceRatio;
            o.idChannel = idChannel;
            o.extendBorders = extendBorders;
            o.threads = threads;
            deep::DefocusStats stats;
            const ImagePtr out = runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
                deep::DefocusOptions run = o;
                run.progress = hook;
                return std::make_shared<deep::DeepImage>(deep::defocus(*image, cam, run, &stats));
            });
            if (returnStats) return py::make_tuple(out, stats);
            return py::cast(out);
        },
        py::arg("image"), py::arg("camera"), py::kw_only(), py::arg("method") = "scatter",
        py::arg("quality") = d.quality, py::arg("max_radius_px") = d.maxRadiusPx,
        py::arg("depth_tolerance") = d.depthTolerance,
        py::arg("stack_tolerance_px") = d.stackTolerancePx,
        py::arg("value_tolerance") = d.valueTolerance, py::arg("volume_slice_px") = d.volumeSlicePx,
        py::arg("volume_slice_ratio") = d.volumeSliceRatio, py::arg("id_channel") = d.idChannel,
        py::arg("extend_borders") = d.extendBorders, py::arg("threads") = 0,
        py::arg("progress") = py::none(), py::arg("return_stats") = false,
        "Thin-lens depth of field on a deep image (exrdeepdefocus --deep): every sample spread "
        "over its circle of confusion with its subpixel coverage, so blurred edges reveal what "
        "they hid. camera: DefocusCamera or a dict of its fields (DefocusCamera.from_header "
        "reads the file's). method: 'scatter' (exact) or 'gather' (fast preview); quality: "
        "lattice cells a pixel side (1, 2, 4, 8); max_radius_px clamps the circle of confusion; "
        "volume_slice_px: thick volumes are cut where their blur crosses multiples of it (0: "
        "not cut); volume_slice_ratio: where the blur is large, steps of this fraction of it. "
        "Returns the deep image (flatten it for the picture), or (image, DefocusStats) with "
        "return_stats. " PYDEEP_PROGRESS_DOC);
}

} // namespace pydeep
