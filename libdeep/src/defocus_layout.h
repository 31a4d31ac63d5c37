// Which channels defocus() blends (float "values": alphas and the colours premultiplied by them)
// and which it carries (UINT). Internal to the library.
#pragma once

#include <deep/deep_image.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace deep::detail {

/// One row of defocus's intermediate images (stacks, slices): samples pixel by pixel, values
/// interleaved (DefocusLayout's nv values, then its UINT values, a sample).
struct InterleavedRow {
    std::vector<std::uint32_t> counts; // a pixel of the row
    std::vector<float> zf, zb;
    std::vector<Mask> masks;
    std::vector<Flags> flags;
    std::vector<float> values;
    std::vector<std::uint32_t> uints;
};

/// An image like `image` (emptyLike) holding `rows`, one a row of its data window.
DeepImage assembleRows(const DeepImage& image, const std::vector<InterleavedRow>& rows,
                       int threads);

struct DefocusLayout {
    std::vector<int> valueChannel; ///< image channel of each value
    std::vector<int> alphaOf;      ///< per value: the value index of its alpha, -1 if none
    std::vector<bool> isAlpha;
    std::vector<int> uintChannel;
    int nv() const { return int(valueChannel.size()); }

    explicit DefocusLayout(const DeepImage& image) {
        std::vector<int> valueIndex(std::size_t(image.channelCount()), -1);
        for (int c = 0; c < image.channelCount(); ++c) {
            const Channel& ch = image.channels()[std::size_t(c)];
            if (ch.type == ChannelType::Uint) {
                uintChannel.push_back(c);
            } else {
                valueIndex[std::size_t(c)] = nv();
                valueChannel.push_back(c);
                isAlpha.push_back(ch.role == ChannelRole::Alpha);
            }
        }
        for (int c : valueChannel) {
            const Channel& ch = image.channels()[std::size_t(c)];
            alphaOf.push_back(ch.role == ChannelRole::Color && ch.alpha >= 0
                                  ? valueIndex[std::size_t(ch.alpha)]
                                  : -1);
        }
    }

    /// Value v of sample s, sanitised: non-finite as 0, alphas clamped to [0, 1]. Returns whether
    /// it had to be changed.
    bool value(const DeepImage& image, std::size_t s, int v, float& out) const {
        float x = image.channelData(valueChannel[std::size_t(v)])[s];
        bool changed = false;
        if (!std::isfinite(x)) {
            x = 0.0f;
            changed = true;
        }
        if (isAlpha[std::size_t(v)] && (x < 0.0f || x > 1.0f)) {
            x = x < 0.0f ? 0.0f : 1.0f;
            changed = true;
        }
        out = x;
        return changed;
    }
};

} // namespace deep::detail
