// Tidying a deep image: split partial overlaps, merge coincident samples, sort (OpenEXR's
// "tidy" state), respecting subpixel masks and the exact overlap model.
//
// Per pixel: every thick sample is cut at every other sample's Z and ZBack that falls inside it,
// with the split rule of deep-semantics.md section 2 (log or linear by the hard-surface flag),
// so that compositing the pieces front to back gives back the sample. Pieces that then coincide
// (same Z and ZBack) are merged by OpenEXR's merge rule when that merge is exact: they must have
// the same mask (as coverage: 0 and full are the same), the same flags and the same id values, and
// be point samples or volumetric (two coincident hard-surface ranges attenuate each other by a
// product of linear ramps, which no single sample represents, so they stay two samples). The
// result is sorted by (Z, ZBack); it is non-overlapping in OpenEXR's sense except where such
// coincident samples remain, and claims the state it measures.
//
// Flattening the tidy image gives the flatten of the original (to rounding): tidy changes the
// representation, not the picture. Samples with a NaN depth are dropped (counted in TidyStats);
// ZBack < Z is swapped.
#pragma once

#include <deep/deep_image.h>

#include <cstddef>

namespace deep {

struct TidyStats {
    std::size_t droppedSamples = 0; ///< NaN depth
    std::size_t swappedDepths = 0;  ///< ZBack < Z
    std::size_t splits = 0;         ///< extra pieces created by cutting
    std::size_t merges = 0;         ///< samples merged away
};

/// Returns the tidy form of `image`. Multithreaded over rows; identical bits for any `threads`
/// (0 = all cores).
DeepImage tidy(const DeepImage& image, int threads = 0, TidyStats* stats = nullptr);

} // namespace deep
