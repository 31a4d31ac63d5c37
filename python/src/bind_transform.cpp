// 2D affine transforms: Affine2D, transform (with exrdeeptransform's translate / scale / rotate
// / matrix choices), transformed_window.
#include "bindings.h"
#include "long_call.h"

#include <deep/transform.h>

#include <pybind11/stl.h>

#include <cmath>

namespace pydeep {

namespace {

deep::Affine2D toAffine(py::handle value, const char* arg) {
    if (py::isinstance<deep::Affine2D>(value)) return value.cast<deep::Affine2D>();
    try {
        const auto v = value.cast<std::vector<double>>();
        if (v.size() == 6) return deep::Affine2D{v[0], v[1], v[2], v[3], v[4], v[5]};
    } catch (const py::cast_error&) {
    }
    argError(arg, "expected an Affine2D or six numbers (a, b, c, d, e, f)");
}

std::vector<double> numbers(py::handle value, const char* arg, std::size_t n1, std::size_t n2) {
    std::vector<double> v;
    if (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)) {
        v.push_back(value.cast<double>());
    } else {
        try {
            v = value.cast<std::vector<double>>();
        } catch (const py::cast_error&) {
        }
    }
    if (v.size() != n1 && v.size() != n2)
        argError(arg, "expected " + std::to_string(n1) +
                          (n2 != n1 ? " or " + std::to_string(n2) : "") + " number(s), got " +
                          py::repr(value).cast<std::string>());
    for (double x : v)
        if (!std::isfinite(x)) argError(arg, "values must be finite");
    return v;
}

ImagePtr transform(const ImagePtr& image, py::object matrix, py::object translate, py::object scale,
                   py::object rotate, py::object center, const std::string& filter, int boxPoints,
                   int threads, std::uint64_t maxPixels, py::object progress) {
    const int given =
        !matrix.is_none() + !translate.is_none() + !scale.is_none() + !rotate.is_none();
    if (given != 1) argError("matrix", "give exactly one of matrix, translate, scale or rotate");
    const deep::Box2i& disp = image->displayWindow();
    double cx = 0.5 * (disp.min.x + disp.max.x + 1), cy = 0.5 * (disp.min.y + disp.max.y + 1);
    if (!center.is_none()) {
        const std::vector<double> c = numbers(center, "center", 2, 2);
        cx = c[0], cy = c[1];
    }
    deep::Affine2D xf;
    if (!matrix.is_none()) {
        xf = toAffine(matrix, "matrix");
    } else if (!translate.is_none()) {
        const std::vector<double> t = numbers(translate, "translate", 2, 2);
        xf = deep::Affine2D::translate(t[0], t[1]);
    } else if (!scale.is_none()) {
        const std::vector<double> s = numbers(scale, "scale", 1, 2);
        xf = deep::Affine2D::scale(s[0], s.back(), cx, cy);
    } else {
        xf = deep::Affine2D::rotate(numbers(rotate, "rotate", 1, 1)[0], cx, cy);
    }
    deep::TransformOptions o;
    o.filter = choose<deep::TransformFilter>(
        "filter", filter,
        {{"nearest", deep::TransformFilter::Nearest}, {"box", deep::TransformFilter::Box}});
    o.boxPoints = boxPoints;
    o.threads = threads;
    o.maxPixels = maxPixels;
    return runLong<ImagePtr>(progress, [&](const ProgressHook& hook) {
        deep::TransformOptions run = o;
        run.progress = hook;
        return std::make_shared<deep::DeepImage>(deep::transform(*image, xf, run));
    });
}

} // namespace

void bindTransform(py::module_& m) {
    py::class_<deep::Affine2D>(m, "Affine2D",
                               "x' = a x + b y + c, y' = d x + e y + f (pixel coordinates, y "
                               "down; C++ deep::Affine2D).")
        .def(py::init([](double a, double b, double c, double d, double e, double f) {
                 return deep::Affine2D{a, b, c, d, e, f};
             }),
             py::arg("a") = 1.0, py::arg("b") = 0.0, py::arg("c") = 0.0, py::arg("d") = 0.0,
             py::arg("e") = 1.0, py::arg("f") = 0.0)
        .def_static("translate", &deep::Affine2D::translate, py::arg("tx"), py::arg("ty"))
        .def_static("scale", &deep::Affine2D::scale, py::arg("sx"), py::arg("sy"), py::arg("cx"),
                    py::arg("cy"), "Scale by (sx, sy) about the point (cx, cy).")
        .def_static("rotate", &deep::Affine2D::rotate, py::arg("degrees"), py::arg("cx"),
                    py::arg("cy"),
                    "Rotation counter-clockwise as seen on screen, about (cx, cy); multiples of "
                    "90 degrees are exact.")
        .def("after", &deep::Affine2D::after, py::arg("first"),
             "The transform that applies `first`, then this one.")
        .def("determinant", &deep::Affine2D::determinant)
        .def("inverse", &deep::Affine2D::inverse, "Raises Error when singular or not finite.")
        .def_readwrite("a", &deep::Affine2D::a)
        .def_readwrite("b", &deep::Affine2D::b)
        .def_readwrite("c", &deep::Affine2D::c)
        .def_readwrite("d", &deep::Affine2D::d)
        .def_readwrite("e", &deep::Affine2D::e)
        .def_readwrite("f", &deep::Affine2D::f)
        .def("__iter__",
             [](const deep::Affine2D& x) {
                 return py::iter(py::make_tuple(x.a, x.b, x.c, x.d, x.e, x.f));
             })
        .def("__repr__", [](const deep::Affine2D& x) {
            return "Affine2D" +
                   py::repr(py::make_tuple(x.a, x.b, x.c, x.d, x.e, x.f)).cast<std::string>();
        });

    const deep::TransformOptions d;
    m.def("transform", &transform, py::arg("image"), py::arg("matrix") = py::none(), py::kw_only(),
          py::arg("translate") = py::none(), py::arg("scale") = py::none(),
          py::arg("rotate") = py::none(), py::arg("center") = py::none(),
          py::arg("filter") = "nearest", py::arg("box_points") = d.boxPoints,
          py::arg("threads") = 0, py::arg("max_pixels") = d.maxPixels,
          py::arg("progress") = py::none(),
          "A new image transformed by one of: matrix (Affine2D or six numbers), translate=(x, y) "
          "pixels (y down), scale=s or (sx, sy) about `center`, rotate=degrees "
          "counter-clockwise about `center` (default: the display window's centre), as "
          "exrdeeptransform. filter: 'nearest' (exact masks) or 'box' (area coverage with "
          "box_points^2 points a subpixel). " PYDEEP_PROGRESS_DOC);

    m.def(
        "transformed_window",
        [](py::object window, py::object matrix) {
            return deep::transformedWindow(toBox(window, "window"), toAffine(matrix, "matrix"));
        },
        py::arg("window"), py::arg("matrix"),
        "The pixel box a window covers after `matrix`, rounded out to whole pixels.");
}

} // namespace pydeep
