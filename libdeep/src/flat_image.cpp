#include <deep/flat_image.h>

namespace deep {

FlatImage::FlatImage(const Box2i& dataWindow, const Box2i& displayWindow,
                     std::vector<std::string> channelNames)
    : dataWindow_(dataWindow), displayWindow_(displayWindow), names_(std::move(channelNames)) {
    planes_.assign(names_.size(), std::vector<float>(pixelCount(), 0.0f));
}

int FlatImage::findChannel(const std::string& name) const {
    for (std::size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == name) return int(i);
    return -1;
}

} // namespace deep
