#include "views.h"

#include <deep/error.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace exrdeepview {

namespace {

std::uint8_t srgb8(float linear) {
    if (!(linear > 0.0f)) return 0; // negative and NaN
    const float v =
        linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
    return std::uint8_t(std::lround(std::min(v, 1.0f) * 255.0f));
}

// A dark-to-bright heat scale: black, purple, red, orange, pale yellow.
std::array<std::uint8_t, 3> heat(double t) {
    static const double stops[5][3] = {
        {0, 0, 0}, {80, 18, 123}, {200, 40, 70}, {250, 140, 20}, {252, 250, 190}};
    t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
    const int i = std::min(int(t), 3);
    const double f = t - i;
    std::array<std::uint8_t, 3> c{};
    for (int k = 0; k < 3; ++k)
        c[std::size_t(k)] =
            std::uint8_t(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
    return c;
}

Rgb8 blank(int w, int h) {
    Rgb8 out;
    out.width = w;
    out.height = h;
    out.pixels.assign(std::size_t(w) * std::size_t(h) * 3, 0);
    return out;
}

void put(Rgb8& img, std::size_t p, const std::array<std::uint8_t, 3>& c) {
    std::copy(c.begin(), c.end(), img.pixels.begin() + std::ptrdiff_t(p * 3));
}

} // namespace

Rgb8 colorView(const deep::FlatImage& flat, float exposure) {
    Rgb8 out = blank(flat.width(), flat.height());
    const float gain = std::exp2(exposure);
    int chans[3] = {flat.findChannel("R"), flat.findChannel("G"), flat.findChannel("B")};
    if (chans[0] < 0 && chans[1] < 0 && chans[2] < 0)
        chans[0] = chans[1] = chans[2] = flat.findChannel("A");
    for (std::size_t p = 0; p < flat.pixelCount(); ++p)
        for (int k = 0; k < 3; ++k)
            out.pixels[p * 3 + std::size_t(k)] =
                chans[k] < 0 ? 0 : srgb8(flat.plane(chans[k])[p] * gain);
    out.max = 1.0;
    return out;
}

Rgb8 mapView(const deep::DeepImage& image, const std::string& map) {
    Rgb8 out = blank(image.width(), image.height());
    const std::size_t n = image.pixelCount();
    if (map == "samples") {
        std::uint32_t most = 0;
        for (std::size_t p = 0; p < n; ++p) most = std::max(most, image.sampleCount(p));
        out.max = most;
        const double scale = most ? std::log1p(double(most)) : 1.0;
        for (std::size_t p = 0; p < n; ++p)
            if (const std::uint32_t c = image.sampleCount(p))
                put(out, p, heat(0.15 + 0.85 * std::log1p(double(c)) / scale));
        return out;
    }
    if (map == "id") {
        int id = -1;
        for (int c = 0; c < image.channelCount() && id < 0; ++c)
            if (image.channels()[std::size_t(c)].role == deep::ChannelRole::Id) id = c;
        if (id < 0) return out;
        for (std::size_t p = 0; p < n; ++p) {
            const deep::SampleRange r = image.samples(p);
            if (!r.count) continue;
            std::size_t near = r.begin;
            for (std::size_t i = r.begin; i < r.end(); ++i)
                if (image.zFront()[i] < image.zFront()[near]) near = i;
            // A fixed hash of the id gives each object its own bright colour.
            std::uint32_t h = image.uintData(id)[near] * 2654435761u;
            h ^= h >> 15;
            put(out, p,
                {std::uint8_t(64 + (h & 0xBF)), std::uint8_t(64 + ((h >> 8) & 0xBF)),
                 std::uint8_t(64 + ((h >> 16) & 0xBF))});
        }
        return out;
    }
    bool (*test)(deep::Mask, deep::Flags) = nullptr;
    if (map == "partial")
        test = [](deep::Mask m, deep::Flags) { return !deep::coversWholePixel(m); };
    else if (map == "hard")
        test = [](deep::Mask, deep::Flags f) { return deep::isHardSurface(f); };
    else if (map == "volume")
        test = [](deep::Mask, deep::Flags f) { return deep::isVolumetric(f); };
    else if (map == "matte")
        test = [](deep::Mask, deep::Flags f) { return deep::isMatte(f); };
    else if (map == "additive")
        test = [](deep::Mask, deep::Flags f) { return deep::isAdditive(f); };
    else
        throw deep::Error("unknown map \"" + map + "\"");
    out.max = 1.0;
    for (std::size_t p = 0; p < n; ++p) {
        const deep::SampleRange r = image.samples(p);
        if (!r.count) continue;
        std::uint32_t hits = 0;
        for (std::size_t i = r.begin; i < r.end(); ++i)
            hits += test(image.masks()[i], image.flags()[i]);
        // Pixels with samples but none of the kind stay dark grey, to tell them from empty ones.
        put(out, p,
            hits ? heat(0.25 + 0.75 * hits / double(r.count))
                 : std::array<std::uint8_t, 3>{40, 40, 40});
    }
    return out;
}

Rgb8 differenceView(const deep::FlatImage& a, const deep::FlatImage& b) {
    Rgb8 out = blank(a.width(), a.height());
    std::vector<std::pair<int, int>> pairs;
    for (int c = 0; c < a.channelCount(); ++c) {
        const std::string& name = a.channelNames()[std::size_t(c)];
        const int cb = b.findChannel(name);
        if (name != "Z" && cb >= 0) pairs.emplace_back(c, cb);
    }
    std::vector<double> diff(a.pixelCount(), 0.0);
    const deep::Box2i& wa = a.dataWindow();
    const deep::Box2i& wb = b.dataWindow();
    for (int y = wa.min.y; y <= wa.max.y; ++y)
        for (int x = wa.min.x; x <= wa.max.x; ++x) {
            const bool inB = wb.intersects(Imath::V2i(x, y));
            double d = 0.0;
            for (const auto& [ca, cb] : pairs) {
                const double vb = inB ? b.at(cb, x, y) : 0.0;
                d = std::max(d, std::fabs(double(a.at(ca, x, y)) - vb));
            }
            diff[a.pixelIndex(x, y)] = std::isfinite(d) ? d : 0.0;
        }
    out.max = diff.empty() ? 0.0 : *std::max_element(diff.begin(), diff.end());
    for (std::size_t p = 0; p < diff.size(); ++p)
        if (diff[p] > 0.0) put(out, p, heat(0.1 + 0.9 * diff[p] / out.max));
    return out;
}

} // namespace exrdeepview
