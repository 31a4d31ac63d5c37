#include <deep/error.h>
#include <deep/mask.h>
#include <deep/pixel_filter.h>

#include <cmath>

namespace deep {

float defaultFilterWidth(PixelFilter f) {
    switch (f) {
    case PixelFilter::Box: return 1.0f;
    case PixelFilter::Gaussian: return 3.0f;
    case PixelFilter::BlackmanHarris: return 3.0f;
    case PixelFilter::Mitchell: return 4.0f;
    }
    return 1.0f;
}

PixelFilter parsePixelFilter(const std::string& name) {
    if (name == "box") return PixelFilter::Box;
    if (name == "gaussian") return PixelFilter::Gaussian;
    if (name == "blackman-harris") return PixelFilter::BlackmanHarris;
    if (name == "mitchell") return PixelFilter::Mitchell;
    throw Error("unknown filter '" + name + "' (box, gaussian, blackman-harris, mitchell)");
}

const char* toString(PixelFilter f) {
    switch (f) {
    case PixelFilter::Box: return "box";
    case PixelFilter::Gaussian: return "gaussian";
    case PixelFilter::BlackmanHarris: return "blackman-harris";
    case PixelFilter::Mitchell: return "mitchell";
    }
    return "?";
}

namespace {

double mitchell(double x) {
    const double B = 1.0 / 3.0, C = 1.0 / 3.0;
    x = std::fabs(x);
    if (x < 1.0)
        return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B)) / 6.0;
    if (x < 2.0)
        return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x +
                (8 * B + 24 * C)) / 6.0;
    return 0.0;
}

} // namespace

double filter1D(PixelFilter f, double width, double x) {
    const double r = 0.5 * width;
    if (std::fabs(x) >= r && f != PixelFilter::Box) return 0.0;
    switch (f) {
    case PixelFilter::Box: return std::fabs(x) <= r ? 1.0 : 0.0;
    case PixelFilter::Gaussian: {
        const double sigma = width / 6.0;
        auto g = [&](double v) { return std::exp(-v * v / (2 * sigma * sigma)); };
        return std::max(0.0, g(x) - g(r));
    }
    case PixelFilter::BlackmanHarris: {
        const double t = (x + r) / (2 * r), pi = 3.14159265358979323846;
        return 0.35875 - 0.48829 * std::cos(2 * pi * t) + 0.14128 * std::cos(4 * pi * t) -
               0.01168 * std::cos(6 * pi * t);
    }
    case PixelFilter::Mitchell: return mitchell(2.0 * x / r);
    }
    return 0.0;
}

SubpixelWeights subpixelWeights(PixelFilter f, double width) {
    SubpixelWeights w;
    // Subpixel centres lie at most half a pixel from their pixel's centre.
    w.radius = int(std::ceil(0.5 * width + 0.5 - 1e-9)) - (f == PixelFilter::Box && width <= 1.0 ? 1 : 0);
    if (w.radius < 0) w.radius = 0;
    const int n = 2 * w.radius + 1;
    w.weights.assign(std::size_t(n * n * 64), 0.0);
    w.totals.assign(std::size_t(n * n), 0.0);
    double sum = 0.0;
    for (int oy = -w.radius; oy <= w.radius; ++oy)
        for (int ox = -w.radius; ox <= w.radius; ++ox) {
            double* row = &w.weights[std::size_t(((oy + w.radius) * n + (ox + w.radius)) * 64)];
            for (int sy = 0; sy < kSubpixelsPerSide; ++sy)
                for (int sx = 0; sx < kSubpixelsPerSide; ++sx) {
                    // Offsets from the output pixel's centre; sy counts up, image y down.
                    const double dx = ox + (sx + 0.5) / 8.0 - 0.5;
                    const double dy = oy + 0.5 - (sy + 0.5) / 8.0;
                    const double v = filter1D(f, width, dx) * filter1D(f, width, dy);
                    row[subpixelIndex(sx, sy)] = v;
                    sum += v;
                }
        }
    if (!(std::fabs(sum) > 0.0)) throw Error("pixel filter of width " + std::to_string(width) + " has no weight");
    for (auto& v : w.weights) v /= sum;
    for (int k = 0; k < n * n; ++k) {
        double t = 0.0;
        for (int b = 0; b < 64; ++b) t += w.weights[std::size_t(k * 64 + b)];
        w.totals[std::size_t(k)] = t;
    }
    return w;
}

} // namespace deep
