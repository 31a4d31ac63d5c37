// Small deep images built in code, for the unit tests of the image operations.
#pragma once

#include <deep/deep_image.h>

#include <cstdint>
#include <vector>

namespace deeptest {

/// One sample at pixel (x, y); `values` follow the image's channel order (UINT values as numbers).
struct TestSample {
    int x = 0, y = 0;
    float zf = 0, zb = 0;
    deep::Mask mask = 0;
    deep::Flags flags = 0;
    std::vector<double> values;
};

/// An image over `dataWindow` with `channels`, holding `samples` (each pixel's samples in the
/// order given; HALF channel values rounded to half). hasMasks is set when any sample has a mask or
/// flags.
deep::DeepImage buildImage(const deep::Box2i& dataWindow, std::vector<deep::Channel> channels,
                           const std::vector<TestSample>& samples);

/// Sample k of pixel (x, y).
TestSample sampleAt(const deep::DeepImage& image, int x, int y, std::uint32_t k);

/// A random image: 0..maxSamples samples a pixel, random masks (including 0, full and NaN
/// patterns), flags, point and volume samples, alpha in [0, 1] with exact 0 and 1, colour <= alpha.
deep::DeepImage randomImage(const deep::Box2i& dataWindow, std::vector<deep::Channel> channels,
                            unsigned seed, int maxSamples = 5);

deep::Channel channel(const char* name, deep::ChannelType type = deep::ChannelType::Float);
inline deep::Box2i box(int x0, int y0, int x1, int y1) {
    return {{x0, y0}, {x1, y1}};
}

} // namespace deeptest
