#include "collapse_fixtures.h"

#include <Imath/half.h>

#include <cmath>
#include <random>

using namespace deep;

namespace deeptest {
namespace {

struct Surface {
    double z0, gx, gy; // depth at the pixel origin, per pixel in x and y
    double nx, ny, c;  // covered where nx * u + ny * v + c >= 0 (u, v in pixels)
    double alpha;
    double r, g, b;
    bool textured;
    Flags flags;
    std::uint32_t id;
};

} // namespace

DeepImage denseImage(const DenseOptions& o) {
    std::mt19937 rng(o.seed);
    auto uniform = [&](double lo, double hi) {
        return std::uniform_real_distribution<double>(lo, hi)(rng);
    };
    const double w = o.width, h = o.height;
    std::vector<Surface> surfaces;
    // Tilted surfaces crossing the image with straight edges, and an opaque background.
    for (int k = 0; k < 3; ++k) {
        Surface s;
        s.z0 = 2.0 + k + uniform(0.0, 0.5);
        s.gx = uniform(-0.05, 0.05);
        s.gy = uniform(-0.05, 0.05);
        const double angle = uniform(0.0, 2.0 * M_PI);
        s.nx = std::cos(angle);
        s.ny = std::sin(angle);
        s.c = -(s.nx * uniform(0.2, 0.8) * w + s.ny * uniform(0.2, 0.8) * h);
        s.alpha = k == 1 ? 0.6 : 1.0;
        s.r = uniform(0.1, 1.0);
        s.g = uniform(0.1, 1.0);
        s.b = uniform(0.1, 1.0);
        s.textured = o.textured;
        s.flags = kFlagHardSurface;
        s.id = std::uint32_t(k + 1);
        surfaces.push_back(s);
    }
    if (o.flatSurface)
        surfaces.push_back(
            {8.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.2, 0.4, 0.6, false, kFlagHardSurface, 9});
    if (o.layered) // each surface keeps to a band 1 deep, with 1 of clearance between bands
        for (std::size_t k = 0; k < surfaces.size(); ++k) {
            surfaces[k].z0 = 2.0 + 2.0 * double(k);
            surfaces[k].gx = 0.5 / w * (k % 2 ? 1 : -1);
            surfaces[k].gy = 0.4 / h;
            if (surfaces[k].gx < 0) surfaces[k].z0 += 0.5;
        }

    struct Hit {
        float zf, zb, r, g, b, a;
        Mask mask;
        Flags flags;
        std::uint32_t id;
    };
    std::vector<std::vector<Hit>> pixels(std::size_t(o.width * o.height));
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            auto& hits = pixels[std::size_t(y * o.width + x)];
            for (int sy = 0; sy < 8; ++sy)
                for (int sx = 0; sx < 8; ++sx) {
                    // Subpixel centre; image y runs down, subpixel rows run up.
                    const double u = x + (sx + 0.5) / 8.0, v = y + 1.0 - (sy + 0.5) / 8.0;
                    const Mask bit = subpixelBit(sx, sy);
                    if (o.volume) {
                        const double zf =
                            o.layered ? 0.5 + 0.2 * u / w : 0.5 + 0.3 * std::sin(u + v);
                        const double zb = zf + (o.layered ? 0.5 : 0.8 + 0.2 * std::cos(3 * u));
                        const double a = 0.15 + 0.1 * std::sin(2 * u + v);
                        hits.push_back({float(zf), float(zb), float(a * 0.8), float(a * 0.9),
                                        float(a), float(a), bit, 0, 100});
                    }
                    for (const Surface& s : surfaces) {
                        if (s.nx * u + s.ny * v + s.c < 0.0) continue;
                        const double z = s.z0 + s.gx * u + s.gy * v;
                        const double t =
                            s.textured ? 0.75 + 0.25 * std::sin(7 * u) * std::cos(5 * v) : 1.0;
                        hits.push_back({float(z), float(z), float(s.alpha * s.r * t),
                                        float(s.alpha * s.g * t), float(s.alpha * s.b * t),
                                        float(s.alpha), bit, s.flags, s.id});
                    }
                }
        }

    const ChannelType type = o.halfChannels ? ChannelType::Half : ChannelType::Float;
    std::vector<Channel> channels;
    for (const char* name : {"R", "G", "B", "A"})
        channels.push_back({name, type, ChannelRole::Color, -1});
    channels.push_back({"id", ChannelType::Uint, ChannelRole::Id, -1});
    DeepImage image(Box2i({0, 0}, {o.width - 1, o.height - 1}), channels);
    std::vector<std::uint32_t> counts;
    for (const auto& p : pixels) counts.push_back(std::uint32_t(p.size()));
    image.setSampleCounts(counts);
    auto stored = [&](float v) { return o.halfChannels ? float(Imath::half(v)) : v; };
    std::size_t i = 0;
    for (const auto& p : pixels)
        for (const Hit& hit : p) {
            image.zFront()[i] = hit.zf;
            image.zBack()[i] = hit.zb;
            image.masks()[i] = hit.mask;
            image.flags()[i] = hit.flags;
            image.channelData(0)[i] = stored(hit.r);
            image.channelData(1)[i] = stored(hit.g);
            image.channelData(2)[i] = stored(hit.b);
            image.channelData(3)[i] = stored(hit.a);
            image.uintData(4)[i] = hit.id;
            ++i;
        }
    image.setHasMasks(true);
    image.setHasZBack(true);
    return image;
}

std::string collapseStructureProblem(const DeepImage& in, const DeepImage& out) {
    if (in.pixelCount() != out.pixelCount()) return "different pixel counts";
    for (std::size_t p = 0; p < in.pixelCount(); ++p) {
        const SampleRange a = in.samples(p), b = out.samples(p);
        const std::string where = "pixel " + std::to_string(p) + ": ";
        Mask inMask = 0, outMask = 0;
        for (std::size_t k = a.begin; k < a.end(); ++k) inMask |= effectiveMask(in.masks()[k]);
        for (std::size_t k = b.begin; k < b.end(); ++k) outMask |= effectiveMask(out.masks()[k]);
        if (inMask != outMask && !(a.count == 0 && b.count == 0))
            return where + "masks do not OR to the input's";
        for (std::size_t k = a.begin; k < a.end(); ++k) {
            const float zf = in.zFront()[k], zb = in.zBack()[k];
            if (!std::isfinite(zf) || !std::isfinite(zb) || zb < zf || isAdditive(in.flags()[k]))
                continue;
            for (int s = 0; s < 64; ++s) {
                if (!coversSubpixel(in.masks()[k], s)) continue;
                bool bounded = false;
                for (std::size_t j = b.begin; j < b.end() && !bounded; ++j)
                    bounded = coversSubpixel(out.masks()[j], s) && out.zFront()[j] <= zf &&
                              out.zBack()[j] >= zb &&
                              isMatte(out.flags()[j]) == isMatte(in.flags()[k]);
                if (!bounded)
                    return where + "sample " + std::to_string(k - a.begin) +
                           " is outside every output sample in subpixel " + std::to_string(s);
            }
        }
    }
    return "";
}

deep::DeepImage onePixel(const std::vector<OnePixelSample>& samples) {
    using namespace deep;
    DeepImage img(Box2i({0, 0}, {0, 0}), {{"R", ChannelType::Float},
                                          {"G", ChannelType::Float},
                                          {"B", ChannelType::Float},
                                          {"A", ChannelType::Float}});
    img.setSampleCounts({std::uint32_t(samples.size())});
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const OnePixelSample& s = samples[i];
        img.zFront()[i] = s.zf;
        img.zBack()[i] = s.zb;
        img.masks()[i] = s.mask;
        img.flags()[i] = s.flags;
        img.channelData(0)[i] = s.r;
        img.channelData(1)[i] = s.g;
        img.channelData(2)[i] = s.b;
        img.channelData(3)[i] = s.a;
    }
    img.setHasZBack(true);
    img.setHasMasks(true);
    return img;
}

} // namespace deeptest
