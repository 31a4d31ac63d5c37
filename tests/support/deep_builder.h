// Small deep images built sample by sample, for tests.
#pragma once

#include <deep/deep_image.h>

#include <vector>

namespace deeptest {

/// One RGBA sample (premultiplied).
struct S {
    float zf = 1, zb = 1;
    float r = 0, g = 0, b = 0, a = 0;
    deep::Mask mask = 0;
    deep::Flags flags = 0;
};

/// A width x height image with FLOAT channels R, G, B, A; pixels[y * width + x] holds the samples
/// of pixel (x, y) in the given order. hasMasks() is set when any sample has a mask or flags.
deep::DeepImage makeImage(int width, int height, const std::vector<std::vector<S>>& pixels);

/// A 1x1 image.
inline deep::DeepImage makePixel(const std::vector<S>& samples) { return makeImage(1, 1, {samples}); }

} // namespace deeptest
