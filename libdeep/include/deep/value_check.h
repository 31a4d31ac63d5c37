// Counting the numerically hostile values of a deep image: what docs/robustness.md's policy
// sanitises, clamps or drops, so that tools can say how much of a file was repaired (or, for
// operations that only move samples, carried through) instead of doing it silently.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

#include <cstddef>
#include <string>

namespace deep {

/// Per kind, the number of values (colour and alpha) or samples (depth) in that case. Masks,
/// flags and UINT channels are bits and are never counted.
struct ValueCounts {
    std::size_t samples = 0;
    std::size_t nonFinite = 0;     ///< NaN or infinite colour/alpha values
    std::size_t alphaNegative = 0; ///< finite alpha < 0
    std::size_t alphaAboveOne = 0; ///< finite alpha > 1
    std::size_t nanDepth = 0;      ///< samples with a NaN Z or ZBack
    std::size_t reversedDepth = 0; ///< samples with ZBack < Z
    std::size_t infiniteDepth = 0; ///< samples whose front (the smaller depth) is -inf, or whose
                                   ///< back is infinite behind a finite front
    std::size_t negativeDepth = 0; ///< samples with a finite Z < 0 (legal: behind the camera plane)
    std::size_t denormal = 0;      ///< nonzero colour/alpha values below FLT_MIN in magnitude

    /// Anything the policy repairs (negative depths and denormals are legal and not counted here).
    bool anyRepaired() const {
        return nonFinite || alphaNegative || alphaAboveOne || nanDepth || reversedDepth ||
               infiniteDepth;
    }
    /// Adds another count of the same kinds (of other samples).
    ValueCounts& operator+=(const ValueCounts& o) {
        samples += o.samples;
        nonFinite += o.nonFinite;
        alphaNegative += o.alphaNegative;
        alphaAboveOne += o.alphaAboveOne;
        nanDepth += o.nanDepth;
        reversedDepth += o.reversedDepth;
        infiniteDepth += o.infiniteDepth;
        negativeDepth += o.negativeDepth;
        denormal += o.denormal;
        return *this;
    }
    /// "2 NaN/infinite value(s), 1 alpha(s) < 0, ..." listing the repaired kinds that occur.
    std::string describe() const;
};

/// Counts every kind over the whole image. Multithreaded over pixels (`threads` 0 = all cores).
ValueCounts countValues(const DeepImage& image, const RunOptions& options = {});

} // namespace deep
