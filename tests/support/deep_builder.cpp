#include "deep_builder.h"

namespace deeptest {

deep::DeepImage makeImage(int width, int height, const std::vector<std::vector<S>>& pixels) {
    using deep::ChannelType;
    deep::DeepImage image(deep::Box2i({0, 0}, {width - 1, height - 1}),
                          {{"R", ChannelType::Float}, {"G", ChannelType::Float},
                           {"B", ChannelType::Float}, {"A", ChannelType::Float}});
    std::vector<std::uint32_t> counts(image.pixelCount(), 0);
    for (std::size_t p = 0; p < pixels.size() && p < counts.size(); ++p) counts[p] = std::uint32_t(pixels[p].size());
    image.setSampleCounts(counts);
    bool masks = false;
    const int R = image.findChannel("R"), G = image.findChannel("G"), B = image.findChannel("B"),
              A = image.findChannel("A");
    for (std::size_t p = 0; p < pixels.size() && p < counts.size(); ++p) {
        std::size_t k = image.sampleOffset(p);
        for (const S& s : pixels[p]) {
            image.zFront()[k] = s.zf;
            image.zBack()[k] = s.zb;
            image.channelData(R)[k] = s.r;
            image.channelData(G)[k] = s.g;
            image.channelData(B)[k] = s.b;
            image.channelData(A)[k] = s.a;
            image.masks()[k] = s.mask;
            image.flags()[k] = s.flags;
            masks = masks || s.mask || s.flags;
            if (s.zb != s.zf) image.setHasZBack(true);
            ++k;
        }
    }
    image.setHasMasks(masks);
    return image;
}

} // namespace deeptest
