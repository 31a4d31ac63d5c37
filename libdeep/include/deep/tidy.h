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
// representation, not the picture. Hostile values follow flatten's policy (docs/robustness.md),
// counted in TidyStats: samples with a NaN depth or a front at -inf are dropped, ZBack < Z is
// swapped, a volume with an infinite back becomes a point at its front, NaN and infinite values
// are read as 0 and alphas are clamped to [0, 1].
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <cstddef>

namespace deep {

struct TidyOptions {
    int threads = 0; ///< 0 = all cores; the bits do not depend on it
    /// A pixel whose samples would be cut into more than `limits.maxPiecesPerPixel` pieces makes
    /// tidy throw Error naming the pixel.
    WorkLimits limits;
    ProgressCallback progress; ///< in row blocks (run_options.h)
};

struct TidyStats {
    std::size_t droppedSamples = 0;  ///< NaN depth, or a front at -inf
    std::size_t swappedDepths = 0;   ///< ZBack < Z
    std::size_t endlessVolumes = 0;  ///< infinite ZBack behind a finite Z: made a point at Z
    std::size_t nonFiniteValues = 0; ///< NaN or infinite colour/alpha values, read as 0
    std::size_t alphaClamped = 0;    ///< finite alphas outside [0, 1], clamped
    std::size_t splits = 0;          ///< extra pieces created by cutting
    std::size_t merges = 0;          ///< samples merged away
    /// Anything the policy repaired (splits and merges are the normal work of tidy).
    bool repaired() const {
        return droppedSamples || swappedDepths || endlessVolumes || nonFiniteValues || alphaClamped;
    }
};

/// Returns the tidy form of `image`. Without `stats`, repairs are reported through logWarning
/// (error.h).
DeepImage tidy(const DeepImage& image, const TidyOptions& options = {}, TidyStats* stats = nullptr);

} // namespace deep
