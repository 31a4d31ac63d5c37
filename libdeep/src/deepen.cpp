#include <deep/deepen.h>
#include <deep/error.h>

#include "op_support.h"

#include <atomic>
#include <cmath>

namespace deep {
namespace {

struct Plan {
    int z = -1, zBack = -1;        // flat planes of the depth, -1 = constant / none
    std::vector<Channel> channels; // deep channels
    std::vector<int> source;       // flat plane of each deep channel
    std::vector<int> alphaSource;  // flat plane of its alpha (premultiplying), -1 if none
};

Plan makePlan(const FlatImage& flat, const DeepenOptions& o) {
    Plan plan;
    if (!o.constantDepth) {
        if (!o.zChannel.empty()) {
            plan.z = flat.findChannel(o.zChannel);
            if (plan.z < 0)
                throw Error("deepen: the flat image has no channel '" + o.zChannel + "' for depth");
        } else {
            plan.z = flat.findChannel("Z");
        }
        if (plan.z >= 0 && flat.channelNames()[std::size_t(plan.z)] == "Z")
            plan.zBack = flat.findChannel("ZBack");
    }
    if (plan.z < 0 && !std::isfinite(o.depth))
        throw Error("deepen: the constant depth must be finite, not " + std::to_string(o.depth));
    for (int c = 0; c < flat.channelCount(); ++c) {
        const std::string& name = flat.channelNames()[std::size_t(c)];
        if (name == "Z" || name == "ZBack" || c == plan.z) continue;
        plan.channels.push_back({name, ChannelType::Float, ChannelRole::Color, -1});
        plan.source.push_back(c);
    }
    assignRoles(plan.channels);
    for (const Channel& ch : plan.channels)
        plan.alphaSource.push_back(!o.premultiplied && ch.role == ChannelRole::Color &&
                                           ch.alpha >= 0
                                       ? plan.source[std::size_t(ch.alpha)]
                                       : -1);
    return plan;
}

} // namespace

DeepImage deepen(const FlatImage& flat, const DeepenOptions& o, DeepenStats* stats) {
    const Plan plan = makePlan(flat, o);
    DeepImage out(flat.dataWindow(), flat.displayWindow(), plan.channels);
    const std::size_t pixels = flat.pixelCount();
    const std::size_t nch = plan.channels.size();

    std::vector<std::uint32_t> counts(pixels, 0);
    std::atomic<std::size_t> empty{0}, nan{0};
    detail::parallelFor(pixels, o.threads, 4096, [&](const tbb::blocked_range<std::size_t>& r) {
        std::size_t e = 0, n = 0;
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            if (plan.z >= 0 && std::isnan(flat.plane(plan.z)[p])) {
                ++n;
                continue;
            }
            bool any = false;
            for (std::size_t c = 0; c < nch && !any; ++c)
                any = flat.plane(plan.source[c])[p] != 0.0f;
            if (any)
                counts[p] = 1;
            else
                ++e;
        }
        empty += e;
        nan += n;
    });
    out.setSampleCounts(counts);

    detail::parallelFor(pixels, o.threads, 4096, [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            if (!counts[p]) continue;
            const std::size_t k = out.sampleOffset(p);
            const float z = plan.z >= 0 ? flat.plane(plan.z)[p] : o.depth;
            const float zb = plan.zBack >= 0 ? flat.plane(plan.zBack)[p] : z;
            out.zFront()[k] = z;
            out.zBack()[k] = std::isnan(zb) ? z : zb;
            out.masks()[k] = o.fullMask ? kMaskFull : kMaskEmpty;
            out.flags()[k] = o.hardSurface ? kFlagHardSurface : kFlagsNone;
            for (std::size_t c = 0; c < nch; ++c) {
                float v = flat.plane(plan.source[c])[p];
                if (plan.alphaSource[c] >= 0) v *= flat.plane(plan.alphaSource[c])[p];
                out.channelData(int(c))[k] = v;
            }
        }
    });
    out.setHasZ(true);
    out.setHasZBack(plan.zBack >= 0);
    out.setHasMasks(o.fullMask || o.hardSurface);
    out.setState(DeepState::Tidy); // at most one sample a pixel
    if (stats) {
        stats->samples = out.sampleCount();
        stats->emptyPixels = empty;
        stats->nanDepths = nan;
    }
    return out;
}

} // namespace deep
