// What each sample of one pixel adds to the pixel's flatten (box filter over its 64 subpixels),
// from the exact compositing kernel's per-sample contributions. Internal (recolor uses it).
#pragma once

#include "composite_kernel.h"

#include <deep/deep_image.h>

#include <cstddef>
#include <vector>

namespace deep::detail {

class PixelShares {
public:
    /// Prepares the samples of range `r` of `image`: depths sanitised and sorted as flatten()
    /// does, subpixels partitioned by the masks. Samples with a NaN depth take no part.
    void prepare(const DeepImage& image, const SampleRange& r);

    /// For per-sample alphas `alpha` (r.count values, clamped to [0, 1]; additive weights are
    /// applied here), writes per sample: `alphaShare`, its contribution to the flattened alpha,
    /// and `transfer`, the flattened colour per unit of its own (premultiplied) colour. Both are
    /// averaged over the 64 subpixels. Returns the flattened alpha (the sum of alphaShare).
    /// Additive fragments are weighted but not summed with each other (flatten sums those of
    /// one depth range), so for them the shares are approximate.
    double compute(const double* alpha, std::vector<double>& alphaShare,
                   std::vector<double>& transfer);

    /// Subpixel groups of the prepared pixel (each compute() composites every one).
    std::size_t groupCount() const { return groups_.size(); }
    /// Starts counting the kernel's steps (compute() throws StepLimitExceeded past `limit`, over
    /// all its calls since; 0 = no limit).
    void startWork(std::uint64_t limit) {
        kernel_.steps = 0;
        kernel_.stepLimit = limit;
    }

private:
    std::size_t count_ = 0;                // samples of the pixel
    std::vector<std::uint32_t> order_;     // valid samples in (Z, ZBack) order
    std::vector<double> zf_, zb_, weight_; // per sorted position
    std::vector<std::uint8_t> kind_;
    std::vector<Mask> mask_;
    std::vector<Mask> groups_;
    // Kernel inputs for one call.
    std::vector<double> kzb_, ka_, kc_, ca_, cc_, out_;
    std::vector<std::uint32_t> index_;
    KernelScratch kernel_;
};

} // namespace deep::detail
