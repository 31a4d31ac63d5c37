#include <deep/error.h>
#include <deep/selection.h>

#include <algorithm>
#include <cmath>

namespace deep {

SampleSelection SampleSelection::byId(const std::string& channel, std::int64_t value) {
    SampleSelection s;
    s.idChannel = channel;
    s.idValue = value;
    return s;
}

SampleSelection SampleSelection::byDepth(float near, float far, bool outside) {
    SampleSelection s;
    s.useDepth = true;
    s.near = near;
    s.far = far;
    s.depthOutside = outside;
    return s;
}

SampleSelector::SampleSelector(const DeepImage& image, const SampleSelection& selection)
    : image_(image), sel_(selection) {
    if (!sel_.idChannel.empty()) {
        idChannel_ = image.findChannel(sel_.idChannel);
        if (idChannel_ < 0) throw Error("no channel named " + sel_.idChannel + " to select ids by");
        idIsUint_ = image.channels()[std::size_t(idChannel_)].type == ChannelType::Uint;
    }
    if (sel_.useDepth && (std::isnan(sel_.near) || std::isnan(sel_.far) || sel_.near > sel_.far))
        throw Error("depth range " + std::to_string(sel_.near) + "," + std::to_string(sel_.far) +
                    " is not a range (near must be <= far)");
}

bool SampleSelector::operator()(std::size_t i) const {
    bool selected = true;
    if (idChannel_ >= 0) {
        if (idIsUint_) {
            selected = std::int64_t(image_.uintData(idChannel_)[i]) == sel_.idValue;
        } else {
            const double v = std::round(double(image_.channelData(idChannel_)[i]));
            selected = v == double(sel_.idValue);
        }
    }
    if (selected && sel_.useDepth) {
        const float zf = image_.zFront()[i], zb = image_.zBack()[i];
        const bool inside = zb > zf ? std::max(zf, sel_.near) < std::min(zb, sel_.far)
                                    : zf >= sel_.near && zf <= sel_.far;
        selected = inside != sel_.depthOutside;
    }
    return selected != sel_.invert;
}

} // namespace deep
