#include "subpixel_curve.h"

#include <deep/crop.h>
#include <deep/error.h>
#include <deep/flatten.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>

namespace exrdeepview {

namespace {

// The samples `which` of pixel (x, y) as a 1x1 image whose masks are full.
deep::DeepImage subImage(const deep::DeepImage& image, int x, int y,
                         const std::vector<std::size_t>& which) {
    deep::DeepImage sub(deep::Box2i({x, y}, {x, y}), image.channels());
    sub.setHasMasks(true);
    const std::uint32_t count = std::uint32_t(which.size());
    sub.setSampleCounts(&count);
    for (std::size_t k = 0; k < which.size(); ++k) {
        const std::size_t i = which[k];
        sub.zFront()[k] = image.zFront()[i];
        sub.zBack()[k] = image.zBack()[i];
        sub.flags()[k] = image.flags()[i];
        sub.masks()[k] = deep::kMaskFull;
        for (int c = 0; c < image.channelCount(); ++c) {
            if (image.channels()[std::size_t(c)].role == deep::ChannelRole::Id)
                sub.uintData(c)[k] = image.uintData(c)[i];
            else
                sub.channelData(c)[k] = image.channelData(c)[i];
        }
    }
    return sub;
}

deep::FlatImage flat1(const deep::DeepImage& img) {
    deep::FlattenOptions fo;
    fo.threads = 1;
    return deep::flatten(img, fo);
}

double alphaOf(const deep::FlatImage& f) {
    const int a = f.findChannel("A");
    return a < 0 ? 0.0 : double(f.plane(a)[0]);
}

} // namespace

deeptools::PixelJson subpixelCurve(const deep::DeepImage& image, int x, int y, int sx, int sy,
                                   int points) {
    if (!image.contains(x, y))
        throw deep::Error("pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                          ") is outside the data window");
    if (sx < 0 || sx > 7 || sy < 0 || sy > 7)
        throw deep::Error("subpixel (" + std::to_string(sx) + ", " + std::to_string(sy) +
                          ") is outside 0..7");
    const deep::SampleRange r = image.samples(x, y);
    const int bit = deep::subpixelIndex(sx, sy);
    std::vector<std::size_t> which;
    for (std::size_t i = r.begin; i < r.end(); ++i)
        if (deep::coversSubpixel(image.masks()[i], bit)) which.push_back(i);
    std::stable_sort(which.begin(), which.end(), [&](std::size_t a, std::size_t b) {
        if (image.zFront()[a] != image.zFront()[b]) return image.zFront()[a] < image.zFront()[b];
        return image.zBack()[a] < image.zBack()[b];
    });
    deeptools::PixelJson ids = deeptools::PixelJson::array();
    for (std::size_t i : which) ids.push_back(i - r.begin);

    const deep::DeepImage sub = subImage(image, x, y, which);
    const deep::FlatImage whole = flat1(sub);
    deeptools::PixelJson flattened = deeptools::PixelJson::object();
    for (int c = 0; c < whole.channelCount(); ++c)
        flattened[whole.channelNames()[std::size_t(c)]] = whole.plane(c)[0];

    std::vector<double> zs;
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (std::size_t k = 0; k < which.size(); ++k) {
        for (float z : {sub.zFront()[k], sub.zBack()[k]})
            if (std::isfinite(z)) {
                zs.push_back(z);
                lo = std::min(lo, double(z));
                hi = std::max(hi, double(z));
            }
    }
    if (!zs.empty()) {
        const double margin = std::max((hi - lo) * 0.05, std::max(std::fabs(hi), 1.0) * 1e-4);
        lo -= margin;
        hi += margin;
        for (int k = 0; k < points; ++k) zs.push_back(lo + (hi - lo) * k / (points - 1));
        std::sort(zs.begin(), zs.end());
        zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
    }
    deep::DeepImage opaque = sub; // mattes counted as ordinary samples
    for (std::size_t k = 0; k < which.size(); ++k) opaque.flags()[k] &= ~deep::kFlagMatte;
    deeptools::PixelJson depth = deeptools::PixelJson::array(),
                         alpha = deeptools::PixelJson::array(),
                         trans = deeptools::PixelJson::array();
    for (double z : zs) {
        const float zf = float(z);
        depth.push_back(zf);
        alpha.push_back(alphaOf(flat1(deep::cropDepth(sub, -FLT_MAX, zf, {false, 1}))));
        trans.push_back(1.0 - alphaOf(flat1(deep::cropDepth(opaque, -FLT_MAX, zf, {false, 1}))));
    }
    return {{"x", x},
            {"y", y},
            {"sx", sx},
            {"sy", sy},
            {"bit", bit},
            {"samples", ids},
            {"flattened", flattened},
            {"curve", {{"z", depth}, {"alpha", alpha}, {"transmittance", trans}}}};
}

} // namespace exrdeepview
