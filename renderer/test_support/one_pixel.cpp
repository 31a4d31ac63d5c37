#include "one_pixel.h"

#include <deep/flatten.h>

namespace render::testing {

deep::DeepImage onePixel(const std::vector<VolumeSegment>& segments,
                         const std::vector<OpaqueSurface>& surfaces) {
    std::vector<deep::Channel> ch = {{"A", deep::ChannelType::Float},
                                     {"B", deep::ChannelType::Float},
                                     {"G", deep::ChannelType::Float},
                                     {"R", deep::ChannelType::Float}};
    deep::assignRoles(ch);
    deep::DeepImage im(deep::Box2i(Imath::V2i(0, 0), Imath::V2i(0, 0)), ch);
    im.setSampleCounts(
        std::vector<std::uint32_t>{std::uint32_t(segments.size() + surfaces.size())});
    im.setHasZBack(true);
    im.setHasMasks(true);
    std::size_t i = 0;
    auto put = [&](float zFront, float zBack, deep::Flags flags, float alpha, glm::vec3 c) {
        im.zFront()[i] = zFront, im.zBack()[i] = zBack;
        im.masks()[i] = deep::kMaskFull;
        im.flags()[i] = flags;
        im.channelData(0)[i] = alpha;
        im.channelData(1)[i] = c.z, im.channelData(2)[i] = c.y, im.channelData(3)[i] = c.x;
        ++i;
    };
    for (const VolumeSegment& s : segments)
        put(s.tFront, s.tBack, deep::kFlagsNone, s.alpha, s.color);
    for (const OpaqueSurface& s : surfaces)
        put(s.depth, s.depth, deep::kFlagHardSurface, 1.0f, s.color);
    return im;
}

std::array<float, 4> flattenOnePixel(const deep::DeepImage& image) {
    deep::FlattenOptions fo;
    fo.channels = {"R", "G", "B", "A"};
    fo.depth = false;
    fo.threads = 1;
    const deep::FlatImage f = deep::flatten(image, fo);
    return {f.plane(0)[0], f.plane(1)[0], f.plane(2)[0], f.plane(3)[0]};
}

} // namespace render::testing
