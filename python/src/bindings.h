// What the binding files share: the holder types, the one function each file registers, and the
// argument conversions every operation uses. The module is a thin layer over the public C++ API
// (libdeep/include/deep): no file here computes anything an operation of the library computes.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pydeep {

namespace py = pybind11;

/// Python's DeepImage and FlatImage hold their C++ image through a shared_ptr, and so does every
/// numpy view of one (in its base), so a view keeps the image alive after the Python object goes.
using ImagePtr = std::shared_ptr<deep::DeepImage>;
using FlatPtr = std::shared_ptr<deep::FlatImage>;

// One registration function a file (bind_<what>.cpp), called in this order by module.cpp.
void bindErrors(py::module_& m);
void bindTypes(py::module_& m);         // Box, Channel, limits
void bindImage(py::module_& m);         // DeepImage, Pixel, masks
void bindFromArrays(py::module_& m);    // DeepImage.from_arrays
void bindFlatImage(py::module_& m);     // FlatImage
void bindIo(py::module_& m);            // read, write, list_parts
void bindFlatIo(py::module_& m);        // read_flat, write_flat
void bindStats(py::module_& m);         // stats, info, measure_state, count_values
void bindFlatten(py::module_& m);       // flatten, flatten_difference
void bindComposite(py::module_& m);     // merge, holdout, tidy
void bindCollapse(py::module_& m);      // collapse
void bindDefocus(py::module_& m);       // DefocusCamera, defocus
void bindEdit(py::module_& m);          // crop, selections, flags, coverage
void bindTransform(py::module_& m);     // Affine2D, transform
void bindDeepenRecolor(py::module_& m); // deepen, recolor

/// A box from a Box or any sequence of four ints (x_min, y_min, x_max, y_max), inclusive as in
/// OpenEXR; ValueError naming `arg` otherwise.
deep::Box2i toBox(py::handle value, const char* arg);

/// An options struct from a bound class instance or a dict of its fields (ValueError naming
/// `arg` otherwise); None gives the default.
template <class T>
T toOptions(py::handle value, const char* arg) {
    if (value.is_none()) return T{};
    if (py::isinstance<T>(value)) return value.cast<T>();
    if (py::isinstance<py::dict>(value)) {
        py::object type = py::type::of<T>();
        return type(**py::reinterpret_borrow<py::dict>(value)).template cast<T>();
    }
    throw py::value_error(std::string(arg) + ": expected " +
                          py::str(py::type::of<T>().attr("__name__")).cast<std::string>() +
                          " or a dict of its fields");
}

/// A file path from a str or an os.PathLike (os.fspath); TypeError otherwise.
std::string pathArg(py::handle value);

/// ValueError "arg: message".
[[noreturn]] void argError(const char* arg, const std::string& message);

/// The value named `name` among `choices`; ValueError naming `arg` and the choices otherwise.
template <class E>
E choose(const char* arg, const std::string& name,
         std::initializer_list<std::pair<const char*, E>> choices) {
    std::string names;
    for (const auto& c : choices) {
        if (name == c.first) return c.second;
        names += std::string(names.empty() ? "'" : ", '") + c.first + "'";
    }
    argError(arg, "expected one of " + names + ", got '" + name + "'");
}

/// The index of channel `name` in `image`, or KeyError naming it and the image's channels.
int requireChannel(const deep::DeepImage& image, const std::string& name);

} // namespace pydeep
