#include <deep/value_check.h>

#include "op_support.h"

#include <tbb/combinable.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace deep {

std::string ValueCounts::describe() const {
    std::string s;
    auto add = [&](std::size_t n, const char* what) {
        if (!n) return;
        s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + what;
    };
    add(nonFinite, "NaN/infinite value(s)");
    add(alphaNegative, "alpha(s) < 0");
    add(alphaAboveOne, "alpha(s) > 1");
    add(nanDepth, "NaN depth(s)");
    add(reversedDepth, "ZBack < Z");
    add(infiniteDepth, "infinite depth(s)");
    return s;
}

ValueCounts countValues(const DeepImage& image, const RunOptions& options) {
    const int threads = options.threads;
    std::vector<const float*> alphas, colors;
    for (int c = 0; c < image.channelCount(); ++c) {
        const Channel& ch = image.channels()[std::size_t(c)];
        if (ch.type == ChannelType::Uint) continue;
        (ch.role == ChannelRole::Alpha ? alphas : colors).push_back(image.channelData(c));
    }
    const float* zf = image.zFront();
    const float* zb = image.zBack();
    const float tiny = std::numeric_limits<float>::min();
    tbb::combinable<ValueCounts> partial;
    detail::parallelFor(
        image.sampleCount(), threads, 4096, [&](const tbb::blocked_range<std::size_t>& r) {
            ValueCounts& v = partial.local();
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                ++v.samples;
                auto value = [&](float x) {
                    if (!std::isfinite(x))
                        ++v.nonFinite;
                    else if (x != 0.0f && std::fabs(x) < tiny)
                        ++v.denormal;
                };
                for (const float* a : alphas) {
                    value(a[k]);
                    if (!std::isfinite(a[k])) continue;
                    if (a[k] < 0.0f)
                        ++v.alphaNegative;
                    else if (a[k] > 1.0f)
                        ++v.alphaAboveOne;
                }
                for (const float* c : colors) value(c[k]);
                if (!image.hasZ()) continue;
                if (std::isnan(zf[k]) || std::isnan(zb[k])) {
                    ++v.nanDepth;
                    continue;
                }
                if (zb[k] < zf[k]) ++v.reversedDepth;
                // As flatten sees it (depths swapped when reversed): a front at -inf, or an endless
                // back.
                const float front = std::min(zf[k], zb[k]), back = std::max(zf[k], zb[k]);
                if (front == -std::numeric_limits<float>::infinity() ||
                    (std::isinf(back) && std::isfinite(front)))
                    ++v.infiniteDepth;
                if (zf[k] < 0.0f && std::isfinite(zf[k])) ++v.negativeDepth;
            }
        });
    ValueCounts total;
    partial.combine_each([&](const ValueCounts& v) { total += v; });
    return total;
}

} // namespace deep
