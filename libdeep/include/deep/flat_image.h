// FlatImage: the result of flattening, one float plane per channel over the data window.
#pragma once

#include <deep/deep_image.h>

#include <string>
#include <vector>

namespace deep {

class FlatImage {
public:
    FlatImage() = default;
    /// An image with every value 0.
    FlatImage(const Box2i& dataWindow, const Box2i& displayWindow, std::vector<std::string> channelNames);

    const Box2i& dataWindow() const { return dataWindow_; }
    const Box2i& displayWindow() const { return displayWindow_; }
    int width() const { return dataWindow_.isEmpty() ? 0 : dataWindow_.max.x - dataWindow_.min.x + 1; }
    int height() const { return dataWindow_.isEmpty() ? 0 : dataWindow_.max.y - dataWindow_.min.y + 1; }
    std::size_t pixelCount() const { return std::size_t(width()) * std::size_t(height()); }
    std::size_t pixelIndex(int x, int y) const {
        return std::size_t(y - dataWindow_.min.y) * std::size_t(width()) + std::size_t(x - dataWindow_.min.x);
    }

    const std::vector<std::string>& channelNames() const { return names_; }
    int channelCount() const { return int(names_.size()); }
    /// Index of the channel named `name`, or -1.
    int findChannel(const std::string& name) const;

    float* plane(int c) { return planes_[std::size_t(c)].data(); }
    const float* plane(int c) const { return planes_[std::size_t(c)].data(); }
    float& at(int c, int x, int y) { return planes_[std::size_t(c)][pixelIndex(x, y)]; }
    float at(int c, int x, int y) const { return planes_[std::size_t(c)][pixelIndex(x, y)]; }

private:
    Box2i dataWindow_{Imath::V2i(0, 0), Imath::V2i(-1, -1)};
    Box2i displayWindow_{Imath::V2i(0, 0), Imath::V2i(-1, -1)};
    std::vector<std::string> names_;
    std::vector<std::vector<float>> planes_;
};

} // namespace deep
