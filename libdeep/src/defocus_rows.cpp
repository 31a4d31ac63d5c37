// The intermediate images of defocus (stacks, slices) assembled from their rows.
#include "defocus_layout.h"
#include "op_support.h"

namespace deep::detail {

DeepImage assembleRows(const DeepImage& image, const std::vector<InterleavedRow>& rows,
                       int threads) {
    const int w = image.width(), h = image.height();
    DeepImage out = emptyLike(image, image.dataWindow());
    std::vector<std::uint32_t> counts;
    counts.reserve(image.pixelCount());
    for (const InterleavedRow& row : rows)
        counts.insert(counts.end(), row.counts.begin(), row.counts.end());
    out.setSampleCounts(counts);
    const DefocusLayout layout(image);
    const int nv = layout.nv();
    const std::size_t nu = layout.uintChannel.size();
    parallelFor(std::size_t(h), threads, 4, [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t y = r.begin(); y != r.end(); ++y) {
            const InterleavedRow& row = rows[y];
            const std::size_t base = out.sampleOffset(y * std::size_t(w)), n = row.zf.size();
            std::copy(row.zf.begin(), row.zf.end(), out.zFront() + base);
            std::copy(row.zb.begin(), row.zb.end(), out.zBack() + base);
            std::copy(row.masks.begin(), row.masks.end(), out.masks() + base);
            std::copy(row.flags.begin(), row.flags.end(), out.flags() + base);
            for (int c = 0; c < nv; ++c) {
                float* dst = out.channelData(layout.valueChannel[std::size_t(c)]) + base;
                for (std::size_t i = 0; i < n; ++i)
                    dst[i] = row.values[i * std::size_t(nv) + std::size_t(c)];
            }
            for (std::size_t c = 0; c < nu; ++c) {
                std::uint32_t* dst = out.uintData(layout.uintChannel[c]) + base;
                for (std::size_t i = 0; i < n; ++i) dst[i] = row.uints[i * nu + c];
            }
        }
    });
    return out;
}

} // namespace deep::detail
