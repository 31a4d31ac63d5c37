#include "ops_fixtures.h"

#include <deep/image_builder.h>

#include <Imath/half.h>

#include <algorithm>
#include <random>

using namespace deep;

namespace deeptest {

Channel channel(const char* name, ChannelType type) {
    Channel c;
    c.name = name;
    c.type = type;
    return c;
}

DeepImage buildImage(const Box2i& dataWindow, std::vector<Channel> channels,
                     const std::vector<TestSample>& samples) {
    DeepImage shape(dataWindow, std::move(channels));
    shape.setHasZBack(true);
    // The samples of each pixel, in the order given.
    std::vector<std::vector<std::size_t>> of(shape.pixelCount());
    for (std::size_t k = 0; k < samples.size(); ++k)
        of[shape.pixelIndex(samples[k].x, samples[k].y)].push_back(k);
    deep::BuildOptions one;
    one.rowsPerBlock = std::max(shape.height(), 1);
    return deep::buildImage(
        shape,
        [&](int, int, deep::SampleBlock& block) {
            for (const std::vector<std::size_t>& pixel : of) {
                for (std::size_t k : pixel) {
                    const TestSample& s = samples[k];
                    const std::size_t i = block.addSample(s.zf, s.zb, s.mask, s.flags);
                    for (std::size_t c = 0; c < shape.channels().size() && c < s.values.size();
                         ++c) {
                        const ChannelType t = shape.channels()[c].type;
                        if (t == ChannelType::Uint)
                            block.uintValues[c][i] = std::uint32_t(s.values[c]);
                        else if (t == ChannelType::Half)
                            block.floatValues[c][i] = float(Imath::half(float(s.values[c])));
                        else
                            block.floatValues[c][i] = float(s.values[c]);
                    }
                }
                block.endPixel();
            }
        },
        one);
}

TestSample sampleAt(const DeepImage& image, int x, int y, std::uint32_t k) {
    const std::size_t i = image.samples(x, y).begin + k;
    TestSample s;
    s.x = x;
    s.y = y;
    s.zf = image.zFront()[i];
    s.zb = image.zBack()[i];
    s.mask = image.masks()[i];
    s.flags = image.flags()[i];
    for (int c = 0; c < image.channelCount(); ++c)
        s.values.push_back(image.channels()[c].type == ChannelType::Uint
                               ? double(image.uintData(c)[i])
                               : double(image.channelData(c)[i]));
    return s;
}

DeepImage randomImage(const Box2i& dataWindow, std::vector<Channel> channels, unsigned seed,
                      int maxSamples) {
    std::mt19937 rng(seed);
    auto uniform = [&](double lo, double hi) {
        return std::uniform_real_distribution<double>(lo, hi)(rng);
    };
    auto pick = [&](int n) { return int(std::uniform_int_distribution<int>(0, n - 1)(rng)); };
    std::vector<TestSample> samples;
    for (int y = dataWindow.min.y; y <= dataWindow.max.y; ++y)
        for (int x = dataWindow.min.x; x <= dataWindow.max.x; ++x) {
            const int n = pick(maxSamples + 1);
            for (int k = 0; k < n; ++k) {
                TestSample s;
                s.x = x;
                s.y = y;
                // Quantised depths so that ties and coincident samples happen.
                s.zf = float(1 + pick(8) * 0.5);
                s.zb = pick(2) ? s.zf : s.zf + float(pick(4) * 0.5 + 0.25);
                const Mask masks[] = {0,
                                      kMaskFull,
                                      kMaskLeftHalf,
                                      kMaskRightHalf,
                                      kMaskBottomHalf,
                                      Mask(1) << pick(64),
                                      (Mask(rng()) << 32) | Mask(rng())};
                s.mask = masks[pick(7)];
                s.flags = Flags(pick(4));
                const double a = pick(5) == 0 ? 0.0 : pick(5) == 0 ? 1.0 : uniform(0, 1);
                for (std::size_t c = 0; c < channels.size(); ++c) {
                    const std::string& name = channels[c].name;
                    if (channels[c].type == ChannelType::Uint)
                        s.values.push_back(pick(4));
                    else if (name == "A" || name == "AR" || name == "AG" || name == "AB")
                        s.values.push_back(a);
                    else
                        s.values.push_back(a * uniform(0, 1));
                }
                samples.push_back(s);
            }
        }
    DeepImage image = buildImage(dataWindow, std::move(channels), samples);
    image.setHasMasks(true);
    return image;
}

} // namespace deeptest
