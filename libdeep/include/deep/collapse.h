// Sample collapsing (the paper's section on sample reduction): the hits of a pixel are grouped
// into clusters and every cluster becomes one deep sample.
//
// A hit is one sample as a renderer produces it: a depth range, an alpha, premultiplied values,
// flags, the subpixels it covers (usually one bit: one ray), and optionally a geometry id and a
// normal. collapse(image) treats every sample of a deep image as a hit over its mask bits;
// sample_accumulator.h feeds hits from a renderer.
//
// Clusters. Hits are visited in a total order (Z, ZBack, flags, id, mask, alpha, values,
// normal, each compared by its bits), so the result does not depend on the order they came in.
// A hit joins the first earlier cluster that it agrees with on every enabled key, else it starts
// one. The keys (each optional, all combinable):
//   - flags: always. Hits join only hits with the same flags, so volumetric (log) hits never
//     join hard surfaces, nor mattes non-mattes. Additive hits and hits with a non-finite or
//     reversed depth or a value out of range are never clustered: they are copied unchanged.
//   - id (`byId`): equal ids (exact).
//   - depth (`depthTolerance`): the spread of the cluster's Z values and the spread of its ZBack
//     values both stay within the tolerance (absolute, or times the cluster's nearest |Z| with
//     `depthRelative`). 0 = equal depths only. Absent: depth does not separate hits.
//   - normal (`normalTolerance`, degrees): within that angle of the cluster's first hit's normal
//     (0 = equal normals). Hits without a normal agree only with hits without one.
//   - colour and alpha (`colorTolerance`, `alphaTolerance`): these act on what the cluster
//     stores, the per-subpixel composite of its hits: in every subpixel a cluster covers, its
//     hits there are composited front to back (the exact kernel of flatten()); when those
//     composites spread by more than the tolerance over the cluster's subpixels (any alpha,
//     or any premultiplied value channel), the cluster is split by subpixel (complete linkage),
//     so that every stored value is within the tolerance of every covered subpixel's own.
// Two more rules keep the result honest; they apply whatever the keys:
//   - layering: a hit does not join a cluster when that would make the cluster's depth range
//     meet another cluster's range in a subpixel both cover while their hits there do not meet
//     (a cluster stretched over a surface that was behind it, say). After clustering this is
//     verified for every pair and a rare violation (possible with thick hits) is repaired by
//     splitting the two clusters back into their hits.
//   - hits of one cluster that meet in depth in a subpixel are combined there, which is exact
//     for coincident volumes and points; so a hit does not join a cluster where it would meet a
//     member in a subpixel and either is opaque (the kernel shares coincident opaque samples
//     equally, which combining some first would change) or both are hard surfaces and one is
//     thick (a product of linear ramps is not a linear ramp).
//
// A cluster becomes one sample: mask = OR of its hits' masks (0 when every hit had mask 0, the
// legacy whole-pixel sample), Z = min Z, ZBack = max ZBack, flags = the hits' flags, alpha and
// values = the mean over its covered subpixels of the per-subpixel composite above. So a
// hard-surface cluster with one hit per subpixel stores the mean alpha and mean colour of its
// hits. A cluster of one hit is that hit, bit for bit. UINT channels (and the id) come from the
// cluster's first hit in the total order.
//
// The sample limit K (`maxSamples`): while more samples remain than K, the two samples whose
// merge changes the flattened pixel least are merged. The change is measured exactly: the
// merged sample is built from the two clusters' per-subpixel composites as above, every subpixel
// the two cover is composited before and after (the kernel; where the subpixel's samples are
// apart in depth, the "over" it reduces to), and the measure is the largest change over the alpha
// and value channels of the box-filtered pixel (ties: the smaller sum over subpixels of their
// largest change, then the earlier pair). Pairs have the same flags. Above 16 samples a lazy
// greedy over pairs within 4 places in depth order (each re-measured when it reaches the top
// after a merge touched it); from 16 down, every pair (within 8 places beyond 32 samples), every
// touched pair re-measured. A volumetric and a hard-surface sample merge only when no two samples
// of the same flags are left and K still is not met; the merged sample then takes whichever
// interpolation (log or linear) changes the pixel less. Mattes and non-mattes never merge, nor
// do copied (additive, invalid) samples: such a pixel may keep more than K samples (counted in
// CollapseStats). The measure ignores copied samples. Cost: about a millisecond a pixel when K
// has hundreds of unclustered hits to merge; K is meant to cap what the tolerances leave.
//
// What is guaranteed (docs/collapse.md proves it):
//   - Exact: with depth, colour and alpha tolerance 0 (the defaults) and no K, clusters hold
//     hits with equal depth ranges and equal per-subpixel composites, so flatten(collapse(x))
//     equals flatten(x) to the rounding of the stored channel type (float, or half).
//   - Bounded: in a subpixel where no two output samples' depth ranges meet (always true when the
//     input's samples in that subpixel do not meet: points at distinct depths, disjoint
//     volumes), the flattened alpha changes by at most n * alphaTolerance and each value
//     channel by at most n * (colorTolerance + alphaTolerance * R), n the number of merged
//     samples covering the subpixel, R the largest |value| composited behind (R <= 1 for
//     colour <= alpha). The box-filtered pixel changes by at most the mean of that over its
//     subpixels. A disabled colour or alpha key gives no bound. K adds at most the sum of the
//     measured merge costs of the pixel (CollapseStats::maxMergeCost bounds it over the image).
//
// Output samples are sorted by (Z, ZBack); copied samples keep their values.
#pragma once

#include <deep/deep_image.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace deep {

struct CollapseOptions {
    // --- Keys (see the header comment) ---
    std::optional<float> depthTolerance = 0.0f; ///< absent: depth does not separate hits
    bool depthRelative = false;                 ///< tolerance times the cluster's nearest |Z|
    bool byId = false;                          ///< hits with different ids never cluster
    std::optional<float> normalTolerance;       ///< degrees; absent: normals are ignored
    std::optional<float> colorTolerance = 0.0f; ///< premultiplied, per channel; absent: averaged
    std::optional<float> alphaTolerance = 0.0f; ///< per alpha channel; absent: averaged
    int maxSamples = 0;                         ///< K; 0 = no limit

    // --- collapse(image) only ---
    std::string idChannel; ///< channel holding the id (byId needs one)
    std::array<std::string, 3> normalChannels{"N.x", "N.y", "N.z"}; ///< for normalTolerance
    int threads = 0; ///< 0 = all cores; the bits do not depend on it

    /// The defaults above: exact (flatten(collapse(x)) == flatten(x)).
    static CollapseOptions exact() { return {}; }
    /// The measured recommendation (docs/collapse.md): depth within 1% of the depth, per-subpixel
    /// alpha within 0.01, colour averaged, at most 16 samples a pixel. On dense renderer-like
    /// hits it keeps about 2% of the samples with a mean flattened error near half precision.
    static CollapseOptions recommended() {
        CollapseOptions o;
        o.depthTolerance = 0.01f;
        o.depthRelative = true;
        o.alphaTolerance = 0.01f;
        o.colorTolerance.reset();
        o.maxSamples = 16;
        return o;
    }
};

struct CollapseStats {
    std::uint64_t inputSamples = 0;
    std::uint64_t outputSamples = 0;
    std::uint64_t copiedSamples = 0;   ///< additive or invalid samples, copied unchanged
    std::uint64_t layeringRepairs = 0; ///< clusters split back into their hits (see header)
    std::uint64_t limitMerges = 0;     ///< merges made to honour maxSamples
    std::uint64_t pixelsOverLimit = 0; ///< pixels left above maxSamples (classes that never merge)
    double maxMergeCost = 0.0;         ///< largest per-pixel sum of measured merge costs
};

/// Collapses every pixel of `image`. The result has `image`'s windows, channels and header, masks
/// when the input has them, and claims DeepState::Sorted (Messy when samples were copied).
/// Throws Error when a key needs a channel the image lacks (`idChannel`, `normalChannels`).
/// Multithreaded over rows: counts first, allocates once, fills.
DeepImage collapse(const DeepImage& image, const CollapseOptions& options = {},
                   CollapseStats* stats = nullptr);

} // namespace deep
