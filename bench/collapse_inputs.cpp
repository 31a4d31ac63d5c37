#include "collapse_inputs.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace bench {
namespace {

struct Rng { // splitmix64: the same scene on every platform
    std::uint64_t s;
    double uniform() {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

struct Plane {
    double z0, gx, gy; // depth at the image centre, change per pixel in x and y
    double ex, ey, ec; // covers (u, v) where ex * u + ey * v + ec >= 0
    double alpha, r, g, b, frequency;
    std::uint32_t id;
};

float half(double v) {
    return float(Imath::half(float(v)));
}

} // namespace

deep::DeepImage makeDenseHits(int width, int height, std::uint64_t seed) {
    Rng rng{seed};
    const double w = width, h = height;
    std::vector<Plane> planes;
    for (int k = 0; k < 5; ++k) {
        Plane p;
        p.z0 = 4.0 + 1.2 * k;
        p.gx = rng.uniform(-3.0, 3.0) / w; // up to 3 units across the image
        p.gy = rng.uniform(-3.0, 3.0) / h;
        const double angle = rng.uniform(0.0, 2.0 * M_PI);
        p.ex = std::cos(angle);
        p.ey = std::sin(angle);
        p.ec = -(p.ex * rng.uniform(0.3, 0.7) * w + p.ey * rng.uniform(0.3, 0.7) * h);
        p.alpha = k == 1 ? 0.4 : k == 3 ? 0.7 : 1.0;
        p.r = rng.uniform(0.2, 0.9);
        p.g = rng.uniform(0.2, 0.9);
        p.b = rng.uniform(0.2, 0.9);
        p.frequency = rng.uniform(0.05, 0.2); // texture cycles a pixel: 5 to 20 pixels a cycle
        p.id = std::uint32_t(k + 1);
        planes.push_back(p);
    }
    planes.push_back({12.0, 0.0, 2.0 / h, 0.0, 0.0, 1.0, 1.0, 0.35, 0.3, 0.25, 0.03, 9}); // ground

    std::vector<deep::Channel> channels;
    for (const char* n : {"R", "G", "B", "A"})
        channels.push_back({n, deep::ChannelType::Half, deep::ChannelRole::Color, -1});
    for (const char* n : {"N.x", "N.y", "N.z"})
        channels.push_back({n, deep::ChannelType::Float, deep::ChannelRole::Color, -1});
    channels.push_back({"id", deep::ChannelType::Uint, deep::ChannelRole::Id, -1});
    deep::DeepImage image(deep::Box2i({0, 0}, {width - 1, height - 1}), channels);

    struct Sample {
        float zf, zb, v[7];
        deep::Mask mask;
        deep::Flags flags;
        std::uint32_t id;
    };
    std::vector<std::uint32_t> counts(image.pixelCount(), 0);
    std::vector<Sample> samples;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const std::size_t first = samples.size();
            for (int sy = 0; sy < 8; ++sy)
                for (int sx = 0; sx < 8; ++sx) {
                    const double u = x + (sx + 0.5) / 8.0, v = y + 1.0 - (sy + 0.5) / 8.0;
                    const deep::Mask bit = deep::subpixelBit(sx, sy);
                    // Fog: one segment a ray from 1 to 3, alpha smooth over tens of pixels.
                    const double fog = 0.12 + 0.08 * std::sin(u / 23.0) * std::cos(v / 31.0);
                    samples.push_back(
                        {1.0f,
                         3.0f,
                         {half(0.7 * fog), half(0.75 * fog), half(0.8 * fog), half(fog), 0, 0, 0},
                         bit,
                         deep::kFlagsNone,
                         100});
                    for (const Plane& p : planes) {
                        if (p.ex * u + p.ey * v + p.ec < 0.0) continue;
                        const double z = p.z0 + p.gx * (u - w / 2) + p.gy * (v - h / 2);
                        const double t = 0.8 + 0.2 * std::sin(2 * M_PI * p.frequency * u) *
                                                   std::cos(2 * M_PI * p.frequency * v);
                        const double n = std::sqrt(1.0 + p.gx * p.gx + p.gy * p.gy);
                        samples.push_back({float(z),
                                           float(z),
                                           {half(p.alpha * p.r * t), half(p.alpha * p.g * t),
                                            half(p.alpha * p.b * t), half(p.alpha),
                                            float(-p.gx / n), float(-p.gy / n), float(1.0 / n)},
                                           bit,
                                           deep::kFlagHardSurface,
                                           p.id});
                    }
                }
            counts[image.pixelIndex(x, y)] = std::uint32_t(samples.size() - first);
        }
    image.setSampleCounts(counts);
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const Sample& s = samples[i];
        image.zFront()[i] = s.zf;
        image.zBack()[i] = s.zb;
        image.masks()[i] = s.mask;
        image.flags()[i] = s.flags;
        for (int c = 0; c < 7; ++c) image.channelData(c)[i] = s.v[c];
        image.uintData(7)[i] = s.id;
    }
    image.setHasMasks(true);
    image.setHasZBack(true);
    return image;
}

deep::DeepImage makeProbe(const deep::DeepImage& image) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < image.sampleCount(); ++k) {
        if (std::isfinite(image.zFront()[k])) lo = std::min(lo, image.zFront()[k]);
        if (std::isfinite(image.zBack()[k])) hi = std::max(hi, image.zBack()[k]);
    }
    if (!(lo <= hi)) lo = hi = 1.0f;
    std::vector<deep::Channel> channels;
    for (const char* n : {"R", "G", "B", "A"})
        channels.push_back({n, deep::ChannelType::Float, deep::ChannelRole::Color, -1});
    deep::DeepImage probe(image.dataWindow(), image.displayWindow(), channels);
    probe.setSampleCounts(std::vector<std::uint32_t>(probe.pixelCount(), 1));
    const Imath::Box2i& w = image.dataWindow();
    const double span = double(image.width() + image.height());
    for (int y = w.min.y; y <= w.max.y; ++y)
        for (int x = w.min.x; x <= w.max.x; ++x) {
            const std::size_t i = probe.pixelIndex(x, y);
            const double t = (x - w.min.x + y - w.min.y + 1.0) / span;
            probe.zFront()[i] = probe.zBack()[i] = float(lo + (hi - lo) * t);
            probe.masks()[i] = deep::kMaskFull;
            probe.flags()[i] = deep::kFlagHardSurface;
            for (int c = 0; c < 3; ++c) probe.channelData(c)[i] = 0.25f;
            probe.channelData(3)[i] = 0.5f;
        }
    probe.setHasMasks(true);
    return probe;
}

} // namespace bench
