// One pixel of a deep image as data: its samples in depth order with masks, flags and ids, and
// its flattened value with and without masks. exrdeepinfo --pixel prints it; exrdeepview serves
// it. The JSON schema is in docs/exrdeepinfo.md.
#pragma once

#include <deep/deep_image.h>

#include <nlohmann/json.hpp>

#include <array>
#include <string>

namespace deeptools {

using PixelJson = nlohmann::ordered_json;

/// Parses "X,Y" (integers, absolute pixel coordinates); throws deep::Error otherwise.
Imath::V2i parsePixel(const std::string& text);

/// The mask as 8 rows of 8 characters, '#' covered and '.' not, top row (sy = 7) first as the
/// image shows it. A legacy mask (0) covers the whole pixel and draws as all '#'.
std::array<std::string, 8> maskRows(deep::Mask mask);

/// Flag bits spelled out: "hard-surface", "matte", "additive", "partial=N", "unknown=0x..";
/// "volumetric" when the hard-surface bit is off.
std::string flagNames(deep::Flags flags);

/// The samples of pixel (x, y) sorted by (Z, ZBack), ties kept in file order, and the pixel's
/// flattened value (a 1x1 crop flattened with the box filter, with masks and with `legacy`).
/// Throws deep::Error naming the data window when (x, y) is outside it.
PixelJson pixelDump(const deep::DeepImage& image, int x, int y, int threads = 0);

/// The dump as text: one line a sample, its mask drawn below it, then the flattened values.
std::string pixelText(const PixelJson& dump);

} // namespace deeptools
