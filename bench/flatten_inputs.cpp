#include "flatten_inputs.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace bench {
namespace {

using deep::Mask;

// splitmix64: the same numbers on every platform (std distributions are not portable).
struct Rng {
    std::uint64_t s;
    std::uint64_t next() {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    int below(int n) { return int(next() % std::uint64_t(n)); }
};

float toHalf(double v) {
    return float(Imath::half(float(v)));
}

Mask rectangle(int x0, int x1, int y0, int y1) {
    Mask m = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) m = deep::setSubpixel(m, x, y);
    return m;
}

// Coverage as a renderer leaves it at edges: mostly full, halves and quarters, a few arbitrary
// rectangles, and rarely scattered bits (the worst case for subpixel grouping).
Mask partialMask(Rng& r) {
    const double u = r.uniform();
    if (u < 0.25) return deep::kMaskFull;
    if (u < 0.65) {
        static const Mask shapes[] = {deep::kMaskLeftHalf,
                                      deep::kMaskRightHalf,
                                      deep::kMaskBottomHalf,
                                      deep::kMaskTopHalf,
                                      deep::kMaskLeftHalf & deep::kMaskBottomHalf,
                                      deep::kMaskRightHalf & deep::kMaskBottomHalf,
                                      deep::kMaskLeftHalf & deep::kMaskTopHalf,
                                      deep::kMaskRightHalf & deep::kMaskTopHalf};
        return shapes[r.below(8)];
    }
    if (u < 0.9) {
        const int x0 = r.below(7), y0 = r.below(7);
        return rectangle(x0, x0 + 1 + r.below(8 - x0), y0, y0 + 1 + r.below(8 - y0));
    }
    const Mask m = r.next();
    return m ? m : deep::kMaskFull;
}

struct Sample {
    float zf, zb, r, g, b, a;
    Mask mask;
    deep::Flags flags;
};

Sample colored(Rng& r, double zf, double zb, double a, Mask m, deep::Flags f) {
    const float ah = toHalf(a);
    return {float(zf),
            float(zb),
            toHalf(ah * r.uniform()),
            toHalf(ah * r.uniform()),
            toHalf(ah * r.uniform()),
            ah,
            m,
            f};
}

using PixelFn = std::function<void(Rng&, int x, int y, std::vector<Sample>&)>;

deep::DeepImage build(int width, int height, std::uint64_t seed, bool masks, const PixelFn& fn) {
    std::vector<deep::Channel> channels{
        {"R", deep::ChannelType::Half, deep::ChannelRole::Color, -1},
        {"G", deep::ChannelType::Half, deep::ChannelRole::Color, -1},
        {"B", deep::ChannelType::Half, deep::ChannelRole::Color, -1},
        {"A", deep::ChannelType::Half, deep::ChannelRole::Alpha, -1}};
    deep::assignRoles(channels);
    deep::DeepImage image(deep::Box2i({0, 0}, {width - 1, height - 1}), channels);
    Rng rng{seed};
    std::vector<std::vector<Sample>> pixels(std::size_t(width) * std::size_t(height));
    std::vector<std::uint32_t> counts(pixels.size());
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            auto& px = pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)];
            fn(rng, x, y, px);
            std::stable_sort(px.begin(), px.end(), [](const Sample& a, const Sample& b) {
                return a.zf < b.zf || (a.zf == b.zf && a.zb < b.zb);
            });
            counts[std::size_t(y) * std::size_t(width) + std::size_t(x)] = std::uint32_t(px.size());
        }
    image.setSampleCounts(counts);
    std::size_t k = 0;
    for (const auto& px : pixels)
        for (const Sample& s : px) {
            image.zFront()[k] = s.zf;
            image.zBack()[k] = s.zb;
            image.channelData(0)[k] = s.r;
            image.channelData(1)[k] = s.g;
            image.channelData(2)[k] = s.b;
            image.channelData(3)[k] = s.a;
            image.masks()[k] = s.mask;
            image.flags()[k] = s.flags;
            ++k;
        }
    image.setHasZBack(true);
    image.setHasMasks(masks);
    return image;
}

// One sample in each unit depth slot [1 + i, 2 + i): never overlapping, half of them points.
void disjointDepths(Rng& r, int i, double& zf, double& zb) {
    zf = 1.0 + i + 0.4 * r.uniform();
    zb = r.uniform() < 0.5 ? zf : zf + 0.5 * r.uniform();
}

} // namespace

const std::vector<Scene>& allScenes() {
    static const std::vector<Scene> all{Scene::Legacy, Scene::MaskedAllFull, Scene::MaskedNoOverlap,
                                        Scene::MaskedOverlapping, Scene::VolumesOverlapping};
    return all;
}

std::string sceneName(Scene s) {
    switch (s) {
    case Scene::Legacy:
        return "legacy";
    case Scene::MaskedAllFull:
        return "masked_all_full";
    case Scene::MaskedNoOverlap:
        return "masked_no_overlap";
    case Scene::MaskedOverlapping:
        return "masked_overlapping";
    case Scene::VolumesOverlapping:
        return "volumes_overlapping";
    }
    return "?";
}

deep::DeepImage makeScene(Scene s, int width, int height, int spp, std::uint64_t seed) {
    switch (s) {
    case Scene::Legacy:
    case Scene::MaskedAllFull:
    case Scene::MaskedNoOverlap: {
        const bool full = s == Scene::MaskedAllFull, partial = s == Scene::MaskedNoOverlap;
        return build(width, height, seed, s != Scene::Legacy,
                     [=](Rng& r, int, int, std::vector<Sample>& px) {
                         for (int i = 0; i < spp; ++i) {
                             double zf, zb;
                             disjointDepths(r, i, zf, zb);
                             const double a = r.uniform(0.05, 0.5);
                             // Drawn in the same order in every scene, so the three share depths
                             // and colours.
                             const Mask m = partialMask(r);
                             const deep::Flags f = r.uniform() < 0.5 ? deep::kFlagHardSurface : 0;
                             px.push_back(colored(r, zf, zb, a,
                                                  partial ? m
                                                  : full  ? deep::kMaskFull
                                                          : 0,
                                                  s == Scene::Legacy ? 0 : f));
                         }
                     });
    }
    case Scene::MaskedOverlapping:
        return build(width, height, seed, true, [=](Rng& r, int, int, std::vector<Sample>& px) {
            for (int i = 0; i < spp; ++i) {
                const double u = r.uniform(), zf = r.uniform(1.0, 4.0);
                const Mask m = partialMask(r);
                if (u < 0.6) { // hard surface, opaque a third of the time
                    const double a = r.uniform() < 0.33 ? 1.0 : r.uniform(0.3, 1.0);
                    px.push_back(
                        colored(r, zf, zf + r.uniform(0.05, 1.0), a, m, deep::kFlagHardSurface));
                } else if (u < 0.85) {
                    px.push_back(
                        colored(r, zf, zf + r.uniform(0.5, 2.0), r.uniform(0.05, 0.5), m, 0));
                } else if (u < 0.95) {
                    px.push_back(
                        colored(r, zf, zf, r.uniform(0.1, 1.0), m, deep::kFlagHardSurface));
                } else { // a holdout through part of the range
                    px.push_back(colored(r, zf, zf + r.uniform(0.1, 1.0), r.uniform(0.3, 1.0), m,
                                         deep::kFlagHardSurface | deep::kFlagMatte));
                }
            }
        });
    case Scene::VolumesOverlapping:
        return build(width, height, seed, false, [=](Rng& r, int, int, std::vector<Sample>& px) {
            for (int i = 0; i < spp; ++i) {
                const double zf = r.uniform(1.0, 4.0);
                const double zb = r.uniform() < 0.2 ? zf : zf + r.uniform(0.3, 2.0);
                px.push_back(colored(r, zf, zb, r.uniform(0.05, 0.5), 0, 0));
            }
        });
    }
    return {};
}

deep::DeepImage makeAccuracySet(int width, int height, std::uint64_t seed) {
    return build(width, height, seed, true, [](Rng& r, int, int y, std::vector<Sample>& px) {
        const int n = 2 + r.below(7);
        for (int i = 0; i < n; ++i) {
            const double zf = r.uniform(1.0, 2.0);
            if (y % 2 == 0) {
                const double a = r.uniform() < 0.25 ? 1.0 : r.uniform(0.2, 1.0);
                px.push_back(colored(r, zf, zf + r.uniform(0.2, 1.5), a, deep::kMaskFull,
                                     deep::kFlagHardSurface));
                continue;
            }
            const Mask m = r.uniform() < 0.3 ? partialMask(r) : deep::kMaskFull;
            const double u = r.uniform();
            if (u < 0.45)
                px.push_back(colored(r, zf, zf + r.uniform(0.2, 1.5), r.uniform(0.2, 1.0), m,
                                     deep::kFlagHardSurface));
            else if (u < 0.85)
                px.push_back(colored(r, zf, zf + r.uniform(0.2, 1.5), r.uniform(0.05, 0.8), m, 0));
            else
                px.push_back(colored(r, zf, zf, r.uniform(0.1, 0.9), m,
                                     r.uniform() < 0.5 ? deep::kFlagHardSurface : 0));
        }
    });
}

} // namespace bench

namespace bench {

deep::DeepImage makeEdgeCaseSet(int width, int height, std::uint64_t seed) {
    std::vector<deep::Channel> channels{
        {"R", deep::ChannelType::Float, deep::ChannelRole::Color, -1},
        {"G", deep::ChannelType::Half, deep::ChannelRole::Color, -1},
        {"B", deep::ChannelType::Half, deep::ChannelRole::Color, -1},
        {"A", deep::ChannelType::Half, deep::ChannelRole::Alpha, -1},
        {"AR", deep::ChannelType::Float, deep::ChannelRole::Alpha, -1},
        {"id", deep::ChannelType::Uint, deep::ChannelRole::Id, -1}};
    deep::assignRoles(channels);
    deep::DeepImage image(deep::Box2i({0, 0}, {width - 1, height - 1}), channels);
    Rng r{seed};
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (auto& c : counts) c = std::uint32_t(r.below(13));
    image.setSampleCounts(counts);
    const float inf = std::numeric_limits<float>::infinity(),
                nan = std::numeric_limits<float>::quiet_NaN();
    auto value = [&](double lo, double hi) -> float {
        const double u = r.uniform();
        if (u < 0.01) return nan;
        if (u < 0.02) return inf;
        if (u < 0.04) return float(r.uniform(-0.5, 1.5)); // out of range
        if (u < 0.10) return 0.0f;
        if (u < 0.18) return 1.0f;
        return float(r.uniform(lo, hi));
    };
    for (std::size_t p = 0; p < image.pixelCount(); ++p) {
        const deep::SampleRange s = image.samples(p);
        float lastZ = 1.0f, lastZb = 1.0f;
        for (std::size_t k = s.begin; k < s.end(); ++k) {
            const double u = r.uniform();
            float zf, zb;
            if (u < 0.15) {
                zf = lastZ;
                zb = lastZb;
            } // coincident with the previous sample
            else if (u < 0.35)
                zf = zb = float(r.uniform(1.0, 5.0));
            else {
                zf = float(r.uniform(1.0, 5.0));
                zb = zf + float(r.uniform(0.0, 2.0));
            }
            const double v = r.uniform();
            if (v < 0.02)
                std::swap(zf, zb);
            else if (v < 0.03)
                zf = nan;
            else if (v < 0.04)
                zb = inf;
            else if (v < 0.045)
                zf = zb = 1e30f;
            else if (v < 0.05)
                zb = zf + 1e-7f;
            lastZ = zf;
            lastZb = zb;
            image.zFront()[k] = zf;
            image.zBack()[k] = zb;
            const float a = value(0.0, 1.0);
            image.channelData(3)[k] = a;
            image.channelData(4)[k] = r.uniform() < 0.5 ? a : value(0.0, 1.0);
            for (int c = 0; c < 3; ++c)
                image.channelData(c)[k] = value(0.0, 1.0) * (std::isfinite(a) ? a : 1.0f);
            image.uintData(5)[k] = std::uint32_t(r.below(5));
            const double m = r.uniform();
            image.masks()[k] = m < 0.2    ? 0
                               : m < 0.35 ? deep::kMaskFull
                               : m < 0.5  ? r.next()
                                          : partialMask(r);
            deep::Flags f = deep::Flags(r.below(8));
            if ((f & deep::kFlagAdditive) && r.uniform() < 0.7)
                f = deep::withPartialCount(f, r.below(256));
            image.flags()[k] = f;
        }
    }
    image.setHasZBack(true);
    image.setHasMasks(true);
    return image;
}

deep::DeepImage makeOverlapPixel(int n, bool hard, bool masked) {
    deep::DeepImage image(deep::Box2i({0, 0}, {0, 0}),
                          {{"R", deep::ChannelType::Float}, {"A", deep::ChannelType::Float}});
    image.setSampleCounts({std::uint32_t(n)});
    std::mt19937_64 rng(7);
    for (int i = 0; i < n; ++i) {
        image.zFront()[i] = float(i) / 1000.0f;
        image.zBack()[i] = float(i) / 1000.0f + 1000.0f;
        image.channelData(0)[i] = 0.01f;
        image.channelData(1)[i] = 0.02f;
        image.masks()[i] = hard || masked ? (rng() | 1) : 0;
        image.flags()[i] = hard ? deep::kFlagHardSurface : deep::kFlagsNone;
    }
    image.setHasZBack(true);
    image.setHasMasks(hard || masked);
    return image;
}

} // namespace bench
