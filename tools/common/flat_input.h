// Reading a flat (non-deep) image, for the tools that take one (exrdeepen, exrdeeprecolor): EXR
// through the library (deep/flat_io.h), other formats through the OpenImageIO module (loaded on
// first use) with the library's size limits.
#pragma once

#include <deep/flat_image.h>

#include <string>

namespace deeptools {

/// Reads subimage 0 of a flat image (EXR or any format OpenImageIO reads) as float planes, with its
/// data and display windows and channel names. Values are as stored (EXR colour is premultiplied).
/// EXR channels with sub-sampling (e.g. luminance/chroma images) are refused.
/// Throws deep::Error naming the file when it cannot be read or is a deep image.
deep::FlatImage readFlatImage(const std::string& path);

} // namespace deeptools
