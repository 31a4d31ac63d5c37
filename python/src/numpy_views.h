// numpy arrays over memory a C++ image owns: no copy, and the array's base holds a shared_ptr to
// the image, so the memory lives as long as any array (or slice of one) over it.
#pragma once

#include "bindings.h"

#include <cstddef>
#include <vector>

namespace pydeep {

/// A capsule owning a copy of `owner`: the base object of every view.
template <class Image>
py::capsule ownerCapsule(const std::shared_ptr<Image>& owner) {
    return py::capsule(new std::shared_ptr<Image>(owner),
                       [](void* p) { delete static_cast<std::shared_ptr<Image>*>(p); });
}

/// Marks `a` read-only (for the arrays whose change would break the image: offsets).
inline void makeReadOnly(py::array& a) {
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
}

/// The array of `shape` (C order) over `data`, owned by `owner`. An empty array when there is no
/// element (an empty vector's data() may be null, which numpy would take as "allocate").
template <class T, class Image>
py::array view(const std::shared_ptr<Image>& owner, T* data, std::vector<py::ssize_t> shape,
               bool writable = true) {
    std::size_t n = 1;
    for (py::ssize_t s : shape) n *= std::size_t(s);
    py::array a = n == 0 ? py::array(py::dtype::of<T>(), shape)
                         : py::array(py::dtype::of<T>(), shape, {}, data, ownerCapsule(owner));
    if (!writable) makeReadOnly(a);
    return a;
}

} // namespace pydeep
