// Sample collapsing (the paper's sample reduction): the hits of a pixel are grouped into
// clusters by the enabled keys (flags always; id, depth, normal, color and alpha tolerances) and
// every cluster becomes one deep sample; the sample limit K then merges the pairs that change the
// flattened pixel least. collapse(image) treats each sample as a hit over its mask bits;
// sample_accumulator.h feeds hits from a renderer. With the default (exact) options
// flatten(collapse(x)) == flatten(x) to the stored type's rounding; mattes never merge with
// non-mattes; the result does not depend on the order of the hits or the thread count. Output
// samples are sorted by (Z, ZBack). The rules, the error bounds and their proofs, and the
// measurements behind the recommended preset: docs/collapse.md.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace deep {

/// How the sample limit K picks its merges (docs/collapse.md, "The sample limit K").
enum class CollapseSearch {
    /// Every candidate pair measured with the exact kernel, the cheapest merged; from the hits.
    /// Its cost grows as n^3 with n mutually overlapping volumes in a pixel.
    Greedy,
    /// The default: a priority queue of neighbours in depth order, each scored with the exact
    /// kernel where few samples share its subpixels and by a cheap estimate elsewhere
    /// (transmittance in front, what the merge moves within its own depth range); every pair
    /// measured exactly near K. Near-linear in the samples; the same flattened error as Greedy
    /// on the measured inputs (docs/collapse.md).
    Queue,
};

struct CollapseOptions {
    // --- Keys (see the header comment) ---
    std::optional<float> depthTolerance = 0.0f; ///< absent: depth does not separate hits
    bool depthRelative = false;                 ///< tolerance times the cluster's nearest |Z|
    bool byId = false;                          ///< hits with different ids never cluster
    std::optional<float> normalTolerance;       ///< degrees; absent: normals are ignored
    std::optional<float> colorTolerance = 0.0f; ///< premultiplied, per channel; absent: averaged
    std::optional<float> alphaTolerance = 0.0f; ///< per alpha channel; absent: averaged
    int maxSamples = 0;                         ///< K; 0 = no limit
    CollapseSearch search = CollapseSearch::Queue; ///< how K picks merges
    /// With the queue and K >= 4: a pixel of 64 or more (and 4 K or more) thick log volumes
    /// spread in depth first has them cut onto common depth bins and joined by bin and alpha
    /// (docs/collapse.md, "Volume bins"; not counted in maxMergeCost); false: the search alone.
    bool volumeBins = true;
    /// Per-pixel bounds (work_limits.h): pieces = the hits' covered subpixels (a hit counts once
    /// per subpixel of its mask), checked before any work; steps = the kernel's compositing steps
    /// plus every comparison and subpixel visit of clustering and of the limit K. A pixel over
    /// either makes collapse() (and TileAccumulator::collapse) throw Error naming it.
    WorkLimits limits;

    // --- collapse(image) only ---
    std::string idChannel; ///< channel holding the id (byId needs one)
    std::array<std::string, 3> normalChannels{"N.x", "N.y", "N.z"}; ///< for normalTolerance
    int threads = 0;           ///< 0 = all cores; the bits do not depend on it
    ProgressCallback progress; ///< in rows (run_options.h)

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
    /// Largest per-pixel sum of the merges' costs: each the exact change of the flattened pixel
    /// with CollapseSearch::Greedy (the sum bounds the pixel's change); with ::Queue exact where
    /// the kernel measured, an estimate elsewhere.
    double maxMergeCost = 0.0;
};

/// Collapses every pixel of `image`. The result has `image`'s windows, channels and header, masks
/// when the input has them, and claims DeepState::Sorted (Messy when samples were copied).
/// Throws Error when a key needs a channel the image lacks (`idChannel`, `normalChannels`), or
/// when a pixel is over `limits` ("collapse: pixel (x, y): N samples overlap and ...").
/// Multithreaded over rows: counts first, allocates once, fills.
DeepImage collapse(const DeepImage& image, const CollapseOptions& options = {},
                   CollapseStats* stats = nullptr);

} // namespace deep
