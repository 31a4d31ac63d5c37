// The small value types: Box (Imath's Box2i), Channel, ReadLimits, WorkLimits, PartInfo, and the
// error type.
#include "bindings.h"
#include "long_call.h"

#include <deep/channel.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/work_limits.h>

#include <pybind11/stl.h>

#include <cstdint>
#include <cstdio>
#include <sstream>

namespace pydeep {

void argError(const char* arg, const std::string& message) {
    throw py::value_error(std::string(arg) + ": " + message);
}

std::string pathArg(py::handle value) {
    py::object p = py::module_::import("os").attr("fspath")(value);
    if (!py::isinstance<py::str>(p)) throw py::type_error("a path must be a str, not bytes");
    return p.cast<std::string>();
}

int requireChannel(const deep::DeepImage& image, const std::string& name) {
    const int c = image.findChannel(name);
    if (c >= 0) return c;
    std::string names;
    for (const deep::Channel& ch : image.channels()) names += (names.empty() ? "" : ", ") + ch.name;
    throw py::key_error("no channel '" + name + "' (the image has " +
                        (names.empty() ? std::string("none") : names) + ")");
}

deep::Box2i toBox(py::handle value, const char* arg) {
    if (py::isinstance<deep::Box2i>(value)) return value.cast<deep::Box2i>();
    if (py::isinstance<py::sequence>(value) && !py::isinstance<py::str>(value)) {
        const py::sequence s = py::reinterpret_borrow<py::sequence>(value);
        if (s.size() == 4) {
            try {
                return deep::Box2i(Imath::V2i(s[0].cast<int>(), s[1].cast<int>()),
                                   Imath::V2i(s[2].cast<int>(), s[3].cast<int>()));
            } catch (const py::cast_error&) {
            }
        }
    }
    argError(arg, "expected a Box or four ints (x_min, y_min, x_max, y_max), got " +
                      py::repr(value).cast<std::string>());
}

namespace {

std::string boxRepr(const deep::Box2i& b) {
    std::ostringstream s;
    s << "Box(" << b.min.x << ", " << b.min.y << ", " << b.max.x << ", " << b.max.y << ")";
    return s.str();
}

int boxWidth(const deep::Box2i& b) {
    return b.isEmpty() ? 0 : b.max.x - b.min.x + 1;
}
int boxHeight(const deep::Box2i& b) {
    return b.isEmpty() ? 0 : b.max.y - b.min.y + 1;
}

} // namespace

void bindErrors(py::module_& m) {
    py::exception<deep::Error> error(m, "Error", PyExc_RuntimeError);
    error.doc() = "Every failure the library reports (a bad or damaged file, a limit, a bad "
                  "argument): the same one-line message the tools print, naming the file where "
                  "one is involved.";
    // Held for the life of the process (translators outlive any module object).
    static PyObject* type = error.inc_ref().ptr();
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const deep::Error& e) {
            // A damaged file's message can quote raw bytes (an attribute name): control bytes
            // and bytes that are not UTF-8 become backslash escapes, so the message stays one
            // line and loses nothing.
            std::string what;
            for (const char* c = e.what(); *c; ++c) {
                const unsigned char u = static_cast<unsigned char>(*c);
                if (u < 0x20 || u == 0x7f) {
                    char esc[8];
                    std::snprintf(esc, sizeof esc, "\\x%02x", u);
                    what += esc;
                } else {
                    what += *c;
                }
            }
            PyObject* message =
                PyUnicode_DecodeUTF8(what.data(), py::ssize_t(what.size()), "backslashreplace");
            PyErr_SetObject(type, message);
            Py_XDECREF(message);
        }
    });
    bindCancelled(m);
}

void bindTypes(py::module_& m) {
    py::class_<deep::Box2i>(m, "Box", py::module_local(),
                            "An integer pixel box, inclusive at both ends as OpenEXR's windows. "
                            "Unpacks as (x_min, y_min, x_max, y_max); any operation taking a "
                            "box also takes such a tuple.")
        .def(py::init([](int x0, int y0, int x1, int y1) {
                 return deep::Box2i(Imath::V2i(x0, y0), Imath::V2i(x1, y1));
             }),
             py::arg("x_min"), py::arg("y_min"), py::arg("x_max"), py::arg("y_max"))
        .def(py::init([](py::sequence s) { return toBox(s, "Box"); }), py::arg("corners"))
        .def_property_readonly("x_min", [](const deep::Box2i& b) { return b.min.x; })
        .def_property_readonly("y_min", [](const deep::Box2i& b) { return b.min.y; })
        .def_property_readonly("x_max", [](const deep::Box2i& b) { return b.max.x; })
        .def_property_readonly("y_max", [](const deep::Box2i& b) { return b.max.y; })
        .def_property_readonly("width", &boxWidth)
        .def_property_readonly("height", &boxHeight)
        .def_property_readonly("is_empty", [](const deep::Box2i& b) { return b.isEmpty(); })
        .def("__iter__",
             [](const deep::Box2i& b) {
                 return py::iter(py::make_tuple(b.min.x, b.min.y, b.max.x, b.max.y));
             })
        .def("__len__", [](const deep::Box2i&) { return 4; })
        .def("__getitem__",
             [](const deep::Box2i& b, int i) {
                 const int v[4] = {b.min.x, b.min.y, b.max.x, b.max.y};
                 if (i < -4 || i > 3) throw py::index_error("Box index out of range");
                 return v[(i + 4) % 4];
             })
        .def("__eq__",
             [](const deep::Box2i& b, py::object other) {
                 try {
                     return b == toBox(other, "other");
                 } catch (const py::value_error&) {
                     return false;
                 }
             })
        .def("__hash__",
             [](const deep::Box2i& b) {
                 return py::hash(py::make_tuple(b.min.x, b.min.y, b.max.x, b.max.y));
             })
        .def("__repr__", &boxRepr);
    py::implicitly_convertible<py::tuple, deep::Box2i>();
    py::implicitly_convertible<py::list, deep::Box2i>();

    py::class_<deep::Channel>(m, "Channel",
                              "A channel of a deep image: name, type as stored in the file "
                              "('half', 'float', 'uint') and role ('color', 'alpha', 'id').")
        .def_readonly("name", &deep::Channel::name)
        .def_property_readonly("type",
                               [](const deep::Channel& c) { return deep::toString(c.type); })
        .def_property_readonly("role",
                               [](const deep::Channel& c) { return deep::toString(c.role); })
        .def_readonly("alpha", &deep::Channel::alpha,
                      "For a color channel: index of the alpha channel it is premultiplied by, "
                      "-1 if none")
        .def("__repr__", [](const deep::Channel& c) {
            return "Channel('" + c.name + "', type='" + deep::toString(c.type) + "', role='" +
                   deep::toString(c.role) + "', alpha=" + std::to_string(c.alpha) + ")";
        });

    const deep::ReadLimits rl;
    py::class_<deep::ReadLimits>(m, "ReadLimits",
                                 "Guards against hostile or damaged files, checked before "
                                 "anything is allocated (C++ deep::ReadLimits).")
        .def(py::init([](std::uint64_t spp, std::uint64_t total, std::uint64_t bytes,
                         std::uint64_t pixels) {
                 return deep::ReadLimits{spp, total, bytes, pixels};
             }),
             py::arg("max_samples_per_pixel") = rl.maxSamplesPerPixel,
             py::arg("max_total_samples") = rl.maxTotalSamples, py::arg("max_bytes") = rl.maxBytes,
             py::arg("max_pixels") = rl.maxPixels)
        .def_readwrite("max_samples_per_pixel", &deep::ReadLimits::maxSamplesPerPixel)
        .def_readwrite("max_total_samples", &deep::ReadLimits::maxTotalSamples)
        .def_readwrite("max_bytes", &deep::ReadLimits::maxBytes)
        .def_readwrite("max_pixels", &deep::ReadLimits::maxPixels)
        .def("__repr__", [](const deep::ReadLimits& l) {
            return "ReadLimits(max_samples_per_pixel=" + std::to_string(l.maxSamplesPerPixel) +
                   ", max_total_samples=" + std::to_string(l.maxTotalSamples) +
                   ", max_bytes=" + std::to_string(l.maxBytes) +
                   ", max_pixels=" + std::to_string(l.maxPixels) + ")";
        });

    const deep::WorkLimits wl;
    py::class_<deep::WorkLimits>(m, "WorkLimits",
                                 "Bounds on the work one pixel may cost (C++ deep::WorkLimits); "
                                 "0 = no limit. A pixel over them makes the operation raise "
                                 "Error naming it.")
        .def(py::init([](std::uint64_t pieces, std::uint64_t steps) {
                 return deep::WorkLimits{pieces, steps};
             }),
             py::arg("max_pieces_per_pixel") = wl.maxPiecesPerPixel,
             py::arg("max_steps_per_pixel") = wl.maxStepsPerPixel)
        .def_readwrite("max_pieces_per_pixel", &deep::WorkLimits::maxPiecesPerPixel)
        .def_readwrite("max_steps_per_pixel", &deep::WorkLimits::maxStepsPerPixel)
        .def("__repr__", [](const deep::WorkLimits& l) {
            return "WorkLimits(max_pieces_per_pixel=" + std::to_string(l.maxPiecesPerPixel) +
                   ", max_steps_per_pixel=" + std::to_string(l.maxStepsPerPixel) + ")";
        });

    py::class_<deep::PartInfo>(m, "PartInfo", "One part of a file, as exrdeepinfo lists it.")
        .def_readonly("index", &deep::PartInfo::index)
        .def_readonly("name", &deep::PartInfo::name)
        .def_readonly("type", &deep::PartInfo::type,
                      "'deepscanline', 'deeptile', 'scanlineimage' or 'tiledimage'")
        .def_readonly("deep", &deep::PartInfo::deep)
        .def("__repr__", [](const deep::PartInfo& p) {
            return "PartInfo(index=" + std::to_string(p.index) + ", name='" + p.name + "', type='" +
                   p.type + "', deep=" + (p.deep ? "True" : "False") + ")";
        });
}

} // namespace pydeep
