// FlatImage in Python: what flatten() returns and what deepen() and recolor() take. One float32
// plane a channel over the data window; channel(name) is a (height, width) view of a plane,
// to_array() the (height, width, channels) copy that numpy and OpenImageIO take.
#include "bindings.h"
#include "numpy_views.h"

#include <deep/flat_io.h>

#include <pybind11/stl.h>

#include <cstring>

namespace pydeep {

namespace {

int requireFlatChannel(const deep::FlatImage& im, const std::string& name) {
    const int c = im.findChannel(name);
    if (c >= 0) return c;
    std::string names;
    for (const std::string& n : im.channelNames()) names += (names.empty() ? "" : ", ") + n;
    throw py::key_error("no channel '" + name + "' (the image has " +
                        (names.empty() ? std::string("none") : names) + ")");
}

py::array plane(const FlatPtr& im, const std::string& name) {
    const int c = requireFlatChannel(*im, name);
    return view(im, im->plane(c), {py::ssize_t(im->height()), py::ssize_t(im->width())});
}

py::array toArray(const deep::FlatImage& im, py::object channels) {
    std::vector<int> which;
    if (channels.is_none()) {
        for (int c = 0; c < im.channelCount(); ++c) which.push_back(c);
    } else {
        for (const std::string& n : channels.cast<std::vector<std::string>>())
            which.push_back(requireFlatChannel(im, n));
    }
    const std::size_t h = std::size_t(im.height()), w = std::size_t(im.width()), nc = which.size();
    py::array_t<float> out({py::ssize_t(h), py::ssize_t(w), py::ssize_t(nc)});
    float* o = out.mutable_data();
    for (std::size_t k = 0; k < nc; ++k) {
        const float* p = im.plane(which[k]);
        for (std::size_t i = 0; i < h * w; ++i) o[i * nc + k] = p[i];
    }
    return std::move(out);
}

FlatPtr fromArray(py::object arrayArg, std::vector<std::string> names, py::object dataWindow,
                  py::object displayWindow) {
    py::array a = py::array::ensure(arrayArg);
    if (!a) argError("array", "expected a numpy array");
    if (a.ndim() == 2) a = a.attr("reshape")(a.shape(0), a.shape(1), 1);
    if (a.ndim() != 3)
        argError("array", "expected shape (height, width, channels) or (height, width)");
    if (a.dtype().kind() != 'f' && a.dtype().kind() != 'u' && a.dtype().kind() != 'i')
        argError("array", "expected a float (or integer) dtype, got " +
                              py::str(a.dtype()).cast<std::string>());
    const py::ssize_t h = a.shape(0), w = a.shape(1), nc = a.shape(2);
    if (py::ssize_t(names.size()) != nc)
        argError("channel_names",
                 std::to_string(names.size()) + " names for " + std::to_string(nc) + " channels");
    for (std::size_t i = 0; i < names.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            if (names[i] == names[j]) argError("channel_names", "'" + names[i] + "' twice");
    deep::Box2i dw(Imath::V2i(0, 0), Imath::V2i(int(w) - 1, int(h) - 1));
    if (!dataWindow.is_none()) {
        dw = toBox(dataWindow, "data_window");
        const py::ssize_t dww = dw.isEmpty() ? 0 : py::ssize_t(dw.max.x) - dw.min.x + 1;
        const py::ssize_t dwh = dw.isEmpty() ? 0 : py::ssize_t(dw.max.y) - dw.min.y + 1;
        if (dww != w || dwh != h)
            argError("array", "(height, width) (" + std::to_string(h) + ", " + std::to_string(w) +
                                  ") does not match the data window's (" + std::to_string(dwh) +
                                  ", " + std::to_string(dww) + ")");
    }
    const deep::Box2i disp = displayWindow.is_none() ? dw : toBox(displayWindow, "display_window");
    const py::array_t<float, py::array::c_style | py::array::forcecast> v(a);
    auto out =
        std::make_shared<deep::FlatImage>(deep::allocateFlatImage("FlatImage", dw, disp, names));
    const std::size_t n = std::size_t(h * w);
    for (py::ssize_t c = 0; c < nc; ++c) {
        float* p = out->plane(int(c));
        for (std::size_t i = 0; i < n; ++i) p[i] = v.data()[i * std::size_t(nc) + std::size_t(c)];
    }
    return out;
}

} // namespace

void bindFlatImage(py::module_& m) {
    py::class_<deep::FlatImage, FlatPtr>(
        m, "FlatImage",
        "A flat image: one float32 plane a channel over the data window (C++ deep::FlatImage), "
        "what flatten() returns. channel(name) is a (height, width) view of a plane, no copy; "
        "to_array() (and numpy.asarray(image)) is a (height, width, channels) copy.")
        .def(py::init([](py::object dataWindow, std::vector<std::string> names,
                         py::object displayWindow) {
                 const deep::Box2i dw = toBox(dataWindow, "data_window");
                 const deep::Box2i disp =
                     displayWindow.is_none() ? dw : toBox(displayWindow, "display_window");
                 // Within the flat readers' limits (2^30 pixels, 2^32 values): Error beyond.
                 return std::make_shared<deep::FlatImage>(
                     deep::allocateFlatImage("FlatImage", dw, disp, names));
             }),
             py::arg("data_window"), py::arg("channel_names"),
             py::arg("display_window") = py::none(), "An image with every value 0.")
        .def_static("from_array", &fromArray, py::arg("array"), py::arg("channel_names"),
                    py::kw_only(), py::arg("data_window") = py::none(),
                    py::arg("display_window") = py::none(),
                    "A flat image from a (height, width, channels) or (height, width) array "
                    "(copied, as float32), channel_names one a channel. The data window "
                    "defaults to (0, 0, width-1, height-1), the display window to it.")
        .def_property_readonly("data_window", &deep::FlatImage::dataWindow)
        .def_property_readonly("display_window", &deep::FlatImage::displayWindow)
        .def_property_readonly("width", &deep::FlatImage::width)
        .def_property_readonly("height", &deep::FlatImage::height)
        .def_property_readonly("channel_names", &deep::FlatImage::channelNames)
        .def("__contains__",
             [](const deep::FlatImage& im, const std::string& n) { return im.findChannel(n) >= 0; })
        .def("channel", &plane, py::arg("name"), "The channel's (height, width) plane, a view.")
        .def("__getitem__", &plane)
        .def("to_array", &toArray, py::arg("channels") = py::none(),
             "The (height, width, channels) float32 array of the channels given (default all, "
             "in channel_names order): a copy.")
        .def(
            "__array__",
            [](const deep::FlatImage& im, py::object dtype) {
                py::array a = toArray(im, py::none());
                return dtype.is_none() ? a : py::array(a.attr("astype")(dtype));
            },
            py::arg("dtype") = py::none())
        .def(
            "_address",
            [](const deep::FlatImage& im, const std::string& n) {
                return std::uintptr_t(im.plane(requireFlatChannel(im, n)));
            },
            py::arg("channel"))
        .def("__repr__", [](const deep::FlatImage& im) {
            std::string names;
            for (const std::string& n : im.channelNames()) names += " " + n;
            return "<libdeep.FlatImage " + std::to_string(im.width()) + "x" +
                   std::to_string(im.height()) + ", channels" + (names.empty() ? " none" : names) +
                   ">";
        });
}

} // namespace pydeep
