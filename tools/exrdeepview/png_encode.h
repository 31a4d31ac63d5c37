// A minimal PNG encoder over zlib for the inspector's images: 8-bit RGB or RGBA, no interlace,
// fast compression (the images go to a browser on the same machine).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace exrdeepview {

/// Encodes `pixels` (width * height * channels bytes, rows top to bottom; channels 3 or 4) as a
/// PNG file held in a string. Throws std::invalid_argument on bad sizes.
std::string encodePng(const std::vector<std::uint8_t>& pixels, int width, int height, int channels);

} // namespace exrdeepview
