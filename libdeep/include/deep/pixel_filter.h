// Pixel reconstruction filters for flatten(): weights of subpixels at their true positions.
#pragma once

#include <deep/flatten.h>

#include <vector>

namespace deep {

/// Default diameter in pixels: Box 1, Gaussian 3, Blackman-Harris 3, Mitchell 4.
float defaultFilterWidth(PixelFilter f);

/// Parses "box", "gaussian", "blackman-harris", "mitchell"; throws Error otherwise.
PixelFilter parsePixelFilter(const std::string& name);
const char* toString(PixelFilter f);

/// The 1D filter of diameter `width` at offset x (pixels from the centre); 0 outside.
/// Gaussian: sigma = width / 6, minus its value at the edge so it reaches 0 there (pbrt's form).
/// Blackman-Harris: the 4-term window over [-width/2, width/2]. Mitchell-Netravali B = C = 1/3
/// scaled so its support [-2, 2] spans the width. Box: 1 inside.
double filter1D(PixelFilter f, double width, double x);

/// Subpixel weights of a separable filter around one output pixel: for each neighbour offset
/// (ox, oy) in [-radius, radius]^2 (pixels, y down as in the image), 64 weights indexed by mask
/// bit, normalised so that all weights sum to 1.
struct SubpixelWeights {
    int radius = 0;
    std::vector<double> weights;   ///< (2r+1)^2 * 64
    std::vector<double> totals;    ///< (2r+1)^2: sum of the 64 weights of each neighbour
    const double* at(int ox, int oy) const {
        return &weights[std::size_t(((oy + radius) * (2 * radius + 1) + (ox + radius)) * 64)];
    }
    double total(int ox, int oy) const {
        return totals[std::size_t((oy + radius) * (2 * radius + 1) + (ox + radius))];
    }
};
SubpixelWeights subpixelWeights(PixelFilter f, double width);

} // namespace deep
