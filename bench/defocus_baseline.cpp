#include "defocus_baseline.h"

#include <deep/error.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace bench {

namespace {

// Pixel weights of a disk of radius r centred on a pixel centre: the share of each pixel's area
// inside (8 x 8 points a pixel), normalised to sum 1.
std::vector<double> diskKernel(double r, int& half) {
    half = int(std::ceil(r + 0.5));
    const int side = 2 * half + 1;
    std::vector<double> k(std::size_t(side * side), 0.0);
    double sum = 0;
    for (int dy = -half; dy <= half; ++dy)
        for (int dx = -half; dx <= half; ++dx) {
            int in = 0;
            for (int j = 0; j < 8; ++j)
                for (int i = 0; i < 8; ++i) {
                    const double x = dx - 0.5 + (i + 0.5) / 8, y = dy - 0.5 + (j + 0.5) / 8;
                    in += x * x + y * y <= std::max(r * r, 0.125);
                }
            k[std::size_t((dy + half) * side + dx + half)] = in;
            sum += in;
        }
    for (double& v : k) v /= sum;
    return k;
}

} // namespace

deep::FlatImage slicedDefocus(const deep::FlatImage& flat, const deep::DefocusCamera& camera,
                              const SlicedDefocusOptions& o) {
    const int cR = flat.findChannel("R"), cG = flat.findChannel("G"), cB = flat.findChannel("B"),
              cA = flat.findChannel("A"), cZ = flat.findChannel("Z");
    if (cR < 0 || cG < 0 || cB < 0 || cA < 0 || cZ < 0)
        throw deep::Error("slicedDefocus: the flat image needs R, G, B, A and Z");
    const int w = flat.width(), h = flat.height();
    const std::size_t n = flat.pixelCount();
    std::vector<double> k(n, 0.0);
    double kmin = INFINITY, kmax = -INFINITY;
    for (std::size_t p = 0; p < n; ++p) {
        const float z = flat.plane(cZ)[p];
        if (!(flat.plane(cA)[p] > 0.0f) || !std::isfinite(z)) continue;
        k[p] = std::clamp(camera.cocScalePixels(z), -o.maxRadiusPx, o.maxRadiusPx);
        kmin = std::min(kmin, k[p]);
        kmax = std::max(kmax, k[p]);
    }
    deep::FlatImage out(flat.dataWindow(), flat.displayWindow(), {"R", "G", "B", "A"});
    if (!(kmax >= kmin)) return out;
    const int slices =
        std::clamp(int(std::ceil((kmax - kmin) / o.sliceWidthPx)), 1, std::max(1, o.maxSlices));
    const double step = (kmax - kmin) / slices;
    auto sliceOf = [&](std::size_t p) {
        return step > 0 ? std::min(slices - 1, int((k[p] - kmin) / step)) : 0;
    };
    const int src[4] = {cR, cG, cB, cA};
    std::vector<float> layer(n * 4), blurred(n * 4), coverage(n, 0.0f);
    auto run = [&] {
        // Far (largest signed CoC) to near, each slice "over" what is behind it.
        for (int s = slices - 1; s >= 0; --s) {
            std::fill(layer.begin(), layer.end(), 0.0f);
            bool any = false;
            for (std::size_t p = 0; p < n; ++p)
                if (flat.plane(cA)[p] > 0.0f && std::isfinite(flat.plane(cZ)[p]) &&
                    sliceOf(p) == s) {
                    for (int c = 0; c < 4; ++c)
                        layer[p * 4 + std::size_t(c)] = flat.plane(src[c])[p];
                    any = true;
                }
            if (!any) continue;
            int half = 0;
            const std::vector<double> kernel = diskKernel(std::abs(kmin + (s + 0.5) * step), half);
            const int side = 2 * half + 1;
            tbb::parallel_for(0, h, [&](int y) {
                for (int x = 0; x < w; ++x) {
                    double acc[4] = {0, 0, 0, 0};
                    for (int dy = -half; dy <= half; ++dy) {
                        const int sy = std::clamp(y - dy, 0, h - 1);
                        for (int dx = -half; dx <= half; ++dx) {
                            const double kw = kernel[std::size_t((dy + half) * side + dx + half)];
                            if (kw == 0.0) continue;
                            const int sx = std::clamp(x - dx, 0, w - 1);
                            const float* v =
                                &layer[(std::size_t(sy) * std::size_t(w) + std::size_t(sx)) * 4];
                            for (int c = 0; c < 4; ++c) acc[c] += kw * v[c];
                        }
                    }
                    for (int c = 0; c < 4; ++c)
                        blurred[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4 +
                                std::size_t(c)] = float(acc[c]);
                }
            });
            for (std::size_t p = 0; p < n; ++p) {
                const float* b = &blurred[p * 4];
                const float t = 1.0f - b[3];
                for (int c = 0; c < 4; ++c) out.plane(c)[p] = b[c] + t * out.plane(c)[p];
                coverage[p] += b[3];
            }
        }
        if (o.normalise)
            for (std::size_t p = 0; p < n; ++p) {
                const float a = out.plane(3)[p], target = std::max(coverage[p], flat.plane(cA)[p]);
                if (!(a > 0.0f) || a >= target) continue;
                const float f = std::min(1.0f, target) / a;
                for (int c = 0; c < 4; ++c) out.plane(c)[p] *= f;
            }
    };
    if (o.threads > 0)
        tbb::task_arena(o.threads).execute(run);
    else
        run();
    return out;
}

} // namespace bench
