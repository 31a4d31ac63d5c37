#include "image_rows.h"

#include <algorithm>
#include <vector>

namespace deep::detail {

bool sameChannels(const std::vector<Channel>& a, const std::vector<Channel>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t c = 0; c < a.size(); ++c)
        if (a[c].name != b[c].name || a[c].type != b[c].type) return false;
    return true;
}

void takeShape(const DeepImage& from, DeepImage& to) {
    if (!sameChannels(to.channels(), from.channels()))
        to = DeepImage(Box2i(Imath::V2i(0, 0), Imath::V2i(-1, -1)), from.channels());
    to.header() = from.header();
    to.setDisplayWindow(from.displayWindow());
    to.setHasZ(from.hasZ());
    to.setHasZBack(from.hasZBack());
    to.setDepthType(from.depthType());
    to.setHasMasks(from.hasMasks());
    to.setState(from.state());
}

void copyRows(const DeepImage& from, int y0, int y1, DeepImage& to) {
    takeShape(from, to);
    const Box2i& w = from.dataWindow();
    const std::size_t firstPixel = from.pixelIndex(w.min.x, y0);
    const std::size_t pixels = std::size_t(y1 - y0 + 1) * std::size_t(from.width());
    std::vector<std::uint32_t> counts(pixels);
    for (std::size_t p = 0; p < pixels; ++p) counts[p] = from.sampleCount(firstPixel + p);
    to.resetForOverwrite(Box2i(Imath::V2i(w.min.x, y0), Imath::V2i(w.max.x, y1)), counts.data());
    const std::size_t begin = from.sampleOffset(firstPixel);
    const std::size_t n = to.sampleCount();
    std::copy_n(from.zFront() + begin, n, to.zFront());
    std::copy_n(from.zBack() + begin, n, to.zBack());
    std::copy_n(from.masks() + begin, n, to.masks());
    std::copy_n(from.flags() + begin, n, to.flags());
    for (int c = 0; c < from.channelCount(); ++c) {
        if (from.channels()[std::size_t(c)].type == ChannelType::Uint)
            std::copy_n(from.uintData(c) + begin, n, to.uintData(c));
        else
            std::copy_n(from.channelData(c) + begin, n, to.channelData(c));
    }
}

} // namespace deep::detail
