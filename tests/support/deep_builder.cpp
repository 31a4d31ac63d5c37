#include "deep_builder.h"

#include <deep/image_builder.h>

#include <algorithm>

namespace deeptest {

deep::DeepImage makeImage(int width, int height, const std::vector<std::vector<S>>& pixels) {
    using deep::ChannelType;
    const deep::DeepImage shape(deep::Box2i({0, 0}, {width - 1, height - 1}),
                                {{"R", ChannelType::Float},
                                 {"G", ChannelType::Float},
                                 {"B", ChannelType::Float},
                                 {"A", ChannelType::Float}});
    const int R = shape.findChannel("R"), G = shape.findChannel("G"), B = shape.findChannel("B"),
              A = shape.findChannel("A");
    bool thick = false;
    deep::BuildOptions one;
    one.rowsPerBlock = std::max(height, 1); // one block: `thick` is written by one thread
    deep::DeepImage image = deep::buildImage(
        shape,
        [&](int y0, int y1, deep::SampleBlock& block) {
            for (std::size_t p = std::size_t(y0) * std::size_t(width);
                 p < std::size_t(y1) * std::size_t(width); ++p) {
                if (p < pixels.size())
                    for (const S& s : pixels[p]) {
                        const std::size_t k = block.addSample(s.zf, s.zb, s.mask, s.flags);
                        block.floatValues[std::size_t(R)][k] = s.r;
                        block.floatValues[std::size_t(G)][k] = s.g;
                        block.floatValues[std::size_t(B)][k] = s.b;
                        block.floatValues[std::size_t(A)][k] = s.a;
                        thick = thick || s.zb != s.zf;
                    }
                block.endPixel();
            }
        },
        one);
    image.setHasZBack(thick);
    return image;
}

} // namespace deeptest
