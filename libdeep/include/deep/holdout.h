// True holdout (Nuke's DeepHoldout done exactly): bake one deep image's occlusion into another.
//
// holdout(src, mask) returns src with every sample attenuated by what `mask`'s samples absorb in
// front of it, per subpixel where masks exist, with depth overlaps between the two split exactly:
// a half-transparent holdout halves what lies behind it (OpenImageIO's deep_holdout instead cuts
// at the holdout's first opaque sample), a holdout behind a sample leaves it untouched, and a
// volume holdout straddling a volume sample attenuates the part behind its front progressively.
//
// The result contains no holdout samples, so it can be merged with other elements that the
// holdout must not cut. Its flatten equals the flatten of merge(src, mask marked matte): per
// subpixel the output samples are the src samples (cut at the holdout's depths) whose alpha and
// colour are set so that, composited front to back, each adds exactly what it added in the
// exact composite with the holdout present (docs/compositing.md). Coincident pieces are solved
// together: in closed form by the merge rule for volumes and points, numerically where hard
// surfaces overlap. The equality holds to float rounding, except where an almost opaque volume
// piece shares a depth slot with a hard surface: a stored alpha stops at the largest float below
// 1 there (differences up to ~3e-4 seen in the tests). A src sample whose attenuated subpixel
// groups differ is written as one sample per group of subpixels, with that group's mask; samples
// left with no alpha and no colour are dropped.
//
// The holdout's alpha comes from its "A" channel (0 where it has none); its colour is ignored.
// Pixels are matched by their (x, y); the result has src's windows and channels, with HALF
// channels stored as FLOAT (rebuilt values need the precision; half would cost ~1e-3). That is the
// default method; HoldoutOptions::method picks one of two faster approximations instead.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

namespace deep {

// How holdout() attenuates src.
enum class HoldoutMethod {
    /// The exact holdout described above (the default).
    Exact,
    /// Approximations for speed, with no depth cuts: every src sample is kept whole and scaled
    /// (alpha, colour, every non-UINT channel) per subpixel group by a factor f = W T_src /
    /// T_out, front to back: W the holdout's transmittance at the sample, T_src the product of
    /// (1 - alpha) of src's samples in front of it in the group (each taken whole), T_out the
    /// same of the result's. So a lone sample, or samples one behind another, add what they add
    /// with the holdout present (exactly for AtFront when nothing straddles); overlapping ones
    /// only approximately. A sample the holdout leaves alone is copied, one held out entirely is
    /// dropped, groups of equal factors share one sample with their masks OR'd; channels keep
    /// src's types (HALF stays HALF). docs/compositing.md measures the flattened error.
    ///
    /// AtFront: W is the holdout's transmittance just in front of the sample's front (Nuke's
    /// DeepMerge holdout takes that factor, without the T_src / T_out correction): the product
    /// of (1 - alpha) of the holdout's samples wholly in front, times the part in front of that
    /// depth of one straddling it (a volume's power law, a hard surface's linear ramp). A
    /// holdout inside a sample's depth range attenuates none of it.
    AtFront,
    /// Averaged: W is the holdout's transmittance averaged over the sample's depth range,
    /// weighted by where the sample absorbs (uniformly along a hard surface, by the power law
    /// along a volume), with the holdout's transmittance taken as exponential between its
    /// boundaries (exact for volume holdouts): a lone sample with a holdout inside its range is
    /// attenuated as the exact holdout's pieces of it together. About 1.5x AtFront's work.
    Averaged,
};

struct HoldoutOptions {
    HoldoutMethod method = HoldoutMethod::Exact;
    int threads = 0;           ///< 0 = all cores; the bits do not depend on it
    ProgressCallback progress; ///< in blocks of pixels (run_options.h)
    WorkLimits limits; ///< per-pixel bound: a pixel over it makes holdout throw Error naming it
};

DeepImage holdout(const DeepImage& src, const DeepImage& mask, const HoldoutOptions& options = {});

} // namespace deep
