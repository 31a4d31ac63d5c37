#include <deep/coverage.h>

#include "op_support.h"

#include <utility>
#include <vector>

namespace deep {
namespace {

void scaleByCoverage(DeepImage& image, bool divide, int threads) {
    std::vector<std::pair<float*, ChannelType>> planes;
    for (int c = 0; c < image.channelCount(); ++c)
        if (image.channels()[c].type != ChannelType::Uint)
            planes.push_back({image.channelData(c), image.channels()[c].type});
    const Mask* masks = image.masks();
    detail::parallelFor(image.sampleCount(), threads, 1 << 14,
                        [&](const tbb::blocked_range<std::size_t>& r) {
                            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                                if (coversWholePixel(masks[i])) continue;
                                const float k = coverage(masks[i]);
                                for (auto& [v, type] : planes)
                                    v[i] = detail::storedValue(type, divide ? v[i] / k : v[i] * k);
                            }
                        });
}

} // namespace

void premultiplyCoverage(DeepImage& image, const RunOptions& options) {
    scaleByCoverage(image, false, options.threads);
}

void unpremultiplyCoverage(DeepImage& image, const RunOptions& options) {
    scaleByCoverage(image, true, options.threads);
}

} // namespace deep
