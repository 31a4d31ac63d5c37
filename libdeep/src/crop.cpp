#include <deep/crop.h>
#include <deep/error.h>
#include <deep/sample_split.h>

#include "op_support.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace deep {
namespace {

std::string boxText(const Box2i& b) {
    return std::to_string(b.min.x) + "," + std::to_string(b.min.y) + " - " +
           std::to_string(b.max.x) + "," + std::to_string(b.max.y);
}

// One kept part of a sample: the depths it spans; `whole` when it is the sample unchanged.
struct Piece {
    float zf, zb;
    bool whole;
};

// The parts of sample [zf, zb] that a depth crop keeps (at most two).
int keptPieces(float zf, float zb, float near, float far, bool outside, Piece out[2]) {
    if (!(zb > zf)) {
        const bool inside = zf >= near && zf <= far;
        if (inside == outside) return 0;
        out[0] = {zf, zb, true};
        return 1;
    }
    if (!outside) {
        const float lo = std::max(zf, near), hi = std::min(zb, far);
        if (!(lo < hi)) return 0;
        out[0] = {lo, hi, lo == zf && hi == zb};
        return 1;
    }
    int n = 0;
    if (zf < near) {
        const float hi = std::min(zb, near);
        out[n++] = {zf, hi, hi == zb};
    }
    if (zb > far) {
        const float lo = std::max(zf, far);
        if (!(n == 1 && out[0].whole)) out[n++] = {lo, zb, lo == zf};
    }
    return n;
}

} // namespace

DeepImage cropBox(const DeepImage& image, const Box2i& box, const RunOptions& options) {
    const int threads = options.threads;
    const Box2i& dw = image.dataWindow();
    const Box2i cut(Imath::V2i(std::max(dw.min.x, box.min.x), std::max(dw.min.y, box.min.y)),
                    Imath::V2i(std::min(dw.max.x, box.max.x), std::min(dw.max.y, box.max.y)));
    if (cut.isEmpty() || image.pixelCount() == 0)
        throw Error("crop box " + boxText(box) + " does not overlap the data window " +
                    boxText(dw));
    DeepImage out = detail::emptyLike(image, cut);
    std::vector<std::uint32_t> counts(out.pixelCount());
    for (int y = cut.min.y; y <= cut.max.y; ++y)
        for (int x = cut.min.x; x <= cut.max.x; ++x)
            counts[out.pixelIndex(x, y)] = image.sampleCount(x, y);
    out.setSampleCounts(counts);

    // Each row of the crop is one contiguous run of samples in the source and in the result.
    const int channels = image.channelCount();
    detail::parallelFor(
        std::size_t(out.height()), threads, 16, [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t row = r.begin(); row != r.end(); ++row) {
                const int y = cut.min.y + int(row);
                const std::size_t s0 = image.sampleOffset(image.pixelIndex(cut.min.x, y));
                const std::size_t s1 = image.samples(image.pixelIndex(cut.max.x, y)).end();
                const std::size_t d0 = out.sampleOffset(out.pixelIndex(cut.min.x, y));
                std::copy(image.zFront() + s0, image.zFront() + s1, out.zFront() + d0);
                std::copy(image.zBack() + s0, image.zBack() + s1, out.zBack() + d0);
                std::copy(image.masks() + s0, image.masks() + s1, out.masks() + d0);
                std::copy(image.flags() + s0, image.flags() + s1, out.flags() + d0);
                for (int c = 0; c < channels; ++c) {
                    if (image.channels()[c].type == ChannelType::Uint)
                        std::copy(image.uintData(c) + s0, image.uintData(c) + s1,
                                  out.uintData(c) + d0);
                    else
                        std::copy(image.channelData(c) + s0, image.channelData(c) + s1,
                                  out.channelData(c) + d0);
                }
            }
        });
    return out;
}

DeepImage cropDepth(const DeepImage& image, float near, float far,
                    const CropDepthOptions& options) {
    const int threads = options.threads;
    const bool keepOutside = options.keepOutside;
    if (std::isnan(near) || std::isnan(far) || near > far)
        throw Error("depth range " + std::to_string(near) + "," + std::to_string(far) +
                    " is not a range (near must be <= far)");
    DeepImage out = detail::emptyLike(image, image.dataWindow());
    // Among overlapping samples, clipping can reorder ZBack ties ([0,10],[1,3] cut at 2) and a
    // split sample's back part can land out of order; disjoint samples stay in order.
    if (image.state() == DeepState::Sorted) out.setState(DeepState::Messy);
    const std::size_t pixels = image.pixelCount();
    const float* zf = image.zFront();
    const float* zb = image.zBack();

    std::vector<std::uint32_t> counts(pixels);
    detail::parallelFor(pixels, threads, 1024, [&](const tbb::blocked_range<std::size_t>& r) {
        Piece pieces[2];
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            const SampleRange s = image.samples(p);
            std::uint32_t n = 0;
            for (std::size_t i = s.begin; i < s.end(); ++i)
                n += std::uint32_t(keptPieces(zf[i], zb[i], near, far, keepOutside, pieces));
            counts[p] = n;
        }
    });
    out.setSampleCounts(counts);

    const int channels = image.channelCount();
    std::vector<int> alphaOf(std::size_t(channels), -1);
    for (int c = 0; c < channels; ++c) {
        const Channel& ch = image.channels()[c];
        alphaOf[c] = ch.role == ChannelRole::Alpha ? c : ch.alpha;
    }
    detail::parallelFor(pixels, threads, 1024, [&](const tbb::blocked_range<std::size_t>& r) {
        Piece pieces[2];
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            const SampleRange s = image.samples(p);
            std::size_t d = out.sampleOffset(p);
            for (std::size_t i = s.begin; i < s.end(); ++i) {
                const int n = keptPieces(zf[i], zb[i], near, far, keepOutside, pieces);
                for (int k = 0; k < n; ++k, ++d) {
                    const Piece& piece = pieces[k];
                    out.masks()[d] = image.masks()[i];
                    out.flags()[d] = image.flags()[i];
                    out.zFront()[d] = piece.zf;
                    out.zBack()[d] = piece.zb;
                    const bool hard = isHardSurface(image.flags()[i]);
                    for (int c = 0; c < channels; ++c) {
                        if (image.channels()[c].type == ChannelType::Uint) {
                            out.uintData(c)[d] = image.uintData(c)[i];
                            continue;
                        }
                        const float v = image.channelData(c)[i];
                        if (piece.whole) {
                            out.channelData(c)[d] = v;
                            continue;
                        }
                        const int a = alphaOf[c];
                        const SplitAlpha part = splitSample(a < 0 ? 0.0 : image.channelData(a)[i],
                                                            hard, zf[i], zb[i], piece.zf, piece.zb);
                        out.channelData(c)[d] = detail::storedValue(
                            image.channels()[c].type,
                            a == c ? float(part.alpha) : float(v * part.colorFactor));
                    }
                }
            }
        }
    });
    return out;
}

} // namespace deep
