#include <deep/flat_image.h>

namespace deep {

FlatImage::FlatImage(const Box2i& dataWindow, const Box2i& displayWindow,
                     std::vector<std::string> channelNames)
    : dataWindow_(dataWindow), displayWindow_(displayWindow), names_(std::move(channelNames)) {
    // Zero each plane in place: copying one zero plane n times reads and writes it all n times.
    planes_.resize(names_.size());
    for (auto& plane : planes_) plane.assign(pixelCount(), 0.0f);
}

int FlatImage::findChannel(const std::string& name) const {
    for (std::size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == name) return int(i);
    return -1;
}

} // namespace deep
