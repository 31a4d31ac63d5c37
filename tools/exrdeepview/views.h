// The inspector's images of one deep image, as 8-bit RGB over its data window (rows top to
// bottom, as OpenEXR's y runs): the flattened colour, per-pixel maps (samples, partial coverage,
// flag kinds, ids) and the difference of two flattens.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>

#include <cstdint>
#include <string>
#include <vector>

namespace exrdeepview {

struct Rgb8 {
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels; ///< width * height * 3
    double max = 0.0; ///< the value the map's top colour stands for (maps and differences)
};

/// R, G, B of `flat` (premultiplied, so shown over black) times 2^exposure, sRGB encoded; a
/// missing colour channel is 0 and an image with only A shows A as grey.
Rgb8 colorView(const deep::FlatImage& flat, float exposure);

/// Per-pixel maps. "samples": sample count, on a log scale up to the image's maximum.
/// "partial": fraction of samples whose mask covers part of the pixel. "hard", "volume",
/// "matte", "additive": fraction of samples with that flag kind. "id": the nearest sample's
/// first id channel, one colour an id (black where there is none). Pixels without samples are
/// black. Throws deep::Error for another name.
Rgb8 mapView(const deep::DeepImage& image, const std::string& map);

/// |a - b| per pixel, the largest over the channels both have (not Z), over a's data window
/// (b's pixels outside its own window count as 0), on a heat scale up to the largest difference.
Rgb8 differenceView(const deep::FlatImage& a, const deep::FlatImage& b);

} // namespace exrdeepview
