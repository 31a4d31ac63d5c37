// Writing a flattened image: float/half EXR keeping the data and display windows (through the
// library, deep/flat_io.h), or a display-referred PNG/TIFF/JPEG of the display window (through the
// OpenImageIO module, loaded on first use).
#pragma once

#include <deep/flat_image.h>
#include <deep/flat_io.h>

#include <string>

namespace deeptools {

struct FlatOutputOptions {
    bool half = false;   ///< EXR: half instead of float (a Z channel stays float)
    bool linear = false; ///< 8/16-bit formats: skip the sRGB transfer
    int bits = 0;    ///< 8/16-bit formats: 8 or 16; 0 = the format's default (PNG/JPEG 8, TIFF 16)
    int threads = 0; ///< EXR: compression threads (0 = one a core)
};

/// True for extensions written as display-referred images (.png, .tif, .tiff, .jpg, .jpeg).
bool isDisplayFormat(const std::string& path);

/// True for the .exr extension (any case), which writeFlatImage() writes through the library.
bool isExrOutput(const std::string& path);

/// The library's options for an EXR output: what writeFlatImage() passes to deep::writeFlatImage.
deep::FlatWriteOptions exrWriteOptions(const FlatOutputOptions& options);

/// Writes `image` to `path`, the format chosen by the extension. EXR gets every channel (ZIP
/// compression, both windows). Display formats get the R, G, B (and A) channels over the display
/// window (outside the data window is transparent black), unpremultiplied and with the sRGB
/// transfer unless `linear`. Throws deep::Error.
void writeFlatImage(const std::string& path, const deep::FlatImage& image,
                    const FlatOutputOptions& options = {});

} // namespace deeptools
