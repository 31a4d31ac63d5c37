// Flat OpenEXR files (deep/flat_io.h): read_flat and write_flat, through OpenEXR.
#include "bindings.h"

#include <deep/flat_io.h>

#include <pybind11/stl.h>

namespace pydeep {

void bindFlatIo(py::module_& m) {
    const deep::FlatReadLimits l;
    py::class_<deep::FlatReadLimits>(m, "FlatReadLimits",
                                     "Guards against hostile flat files, checked before the planes "
                                     "are allocated (C++ deep::FlatReadLimits).")
        .def(py::init([](std::uint64_t pixels, std::uint64_t values) {
                 return deep::FlatReadLimits{pixels, values};
             }),
             py::arg("max_pixels") = l.maxPixels, py::arg("max_values") = l.maxValues)
        .def_readwrite("max_pixels", &deep::FlatReadLimits::maxPixels)
        .def_readwrite("max_values", &deep::FlatReadLimits::maxValues)
        .def("__repr__", [](const deep::FlatReadLimits& x) {
            return "FlatReadLimits(max_pixels=" + std::to_string(x.maxPixels) +
                   ", max_values=" + std::to_string(x.maxValues) + ")";
        });

    m.def(
        "read_flat",
        [](py::object path, py::object limits) {
            const std::string p = pathArg(path);
            deep::FlatReadOptions o;
            o.limits = toOptions<deep::FlatReadLimits>(limits, "limits");
            py::gil_scoped_release release;
            return std::make_shared<deep::FlatImage>(deep::readFlatImage(p, o));
        },
        py::arg("path"), py::kw_only(), py::arg("limits") = py::none(),
        "Reads part 0 of a flat OpenEXR file (scanline or tiled) as a FlatImage: every channel "
        "as a float plane in OpenImageIO's order (by layer, R, G, B, A, Z first), both windows; "
        "uint channels scaled to [0, 1]. Raises Error naming the file (a deep file, damaged, "
        "over `limits`: FlatReadLimits or a dict).");

    m.def(
        "write_flat",
        [](py::object path, const FlatPtr& image, const std::string& compression, bool half) {
            const std::string p = pathArg(path);
            deep::FlatWriteOptions o;
            o.compression = choose<deep::FlatCompression>("compression", compression,
                                                          {{"none", deep::FlatCompression::None},
                                                           {"rle", deep::FlatCompression::Rle},
                                                           {"zips", deep::FlatCompression::Zips},
                                                           {"zip", deep::FlatCompression::Zip},
                                                           {"piz", deep::FlatCompression::Piz},
                                                           {"pxr24", deep::FlatCompression::Pxr24},
                                                           {"b44", deep::FlatCompression::B44},
                                                           {"b44a", deep::FlatCompression::B44a},
                                                           {"dwaa", deep::FlatCompression::Dwaa},
                                                           {"dwab", deep::FlatCompression::Dwab}});
            o.half = half;
            py::gil_scoped_release release;
            deep::writeFlatImage(p, *image, o);
        },
        py::arg("path"), py::arg("image"), py::kw_only(), py::arg("compression") = "zip",
        py::arg("half") = false,
        "Writes a FlatImage as a single-part scanline OpenEXR file (overwriting `path`) with "
        "both windows and every channel, as exrdeepflatten writes .exr: float, or half with "
        "`half` (a channel named Z stays float). compression: 'none', 'rle', 'zips', 'zip' "
        "(default), 'piz', 'pxr24', 'b44', 'b44a', 'dwaa' or 'dwab' (the last five lossy).");
}

} // namespace pydeep
