// The extension module libdeep._libdeep; python/libdeep/__init__.py re-exports it.
#include "bindings.h"

#include <deep/version.h>

PYBIND11_MODULE(_libdeep, m) {
    m.doc() = "Deep OpenEXR images with 8x8 subpixel masks: the libdeep C++ library in Python.";
    m.attr("__version__") = deep::versionString();
    pydeep::bindErrors(m);
    pydeep::bindTypes(m);
    pydeep::bindImage(m);
    pydeep::bindFromArrays(m);
    pydeep::bindFlatImage(m);
    pydeep::bindIo(m);
    pydeep::bindFlatIo(m);
    pydeep::bindStats(m);
    pydeep::bindFlatten(m);
    pydeep::bindComposite(m);
    pydeep::bindCollapse(m);
    pydeep::bindDefocus(m);
    pydeep::bindEdit(m);
    pydeep::bindTransform(m);
    pydeep::bindDeepenRecolor(m);
}
