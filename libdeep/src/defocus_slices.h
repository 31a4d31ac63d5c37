// A step of defocus(): thick volume samples cut in depth on one grid of blur for the whole image.
// The grid's slice j holds the depths whose signed CoC scale k(z) lies in [k_j, k_{j+1}) pixels:
// k_j = j d up to |k| = n d (d = DefocusOptions::volumeSlicePx, n = ceil(1 / r), r =
// DefocusOptions::volumeSliceRatio), beyond it steps of a factor 1 + r (k_j = n d (1 + r)^(j - n),
// odd in j), so no slice's blur changes by more than d or by more than a fraction r of itself,
// whichever is larger (r = 0: steps of d everywhere). Each piece is then scattered with its own
// blur (a fog slab spanning the focus plane is sharp only where it is near it), and pieces of
// neighbouring pixels that share a slice add up as one layer while slices composite front to back,
// whatever depth boundaries the renderer gave each pixel. Internal to the library.
#pragma once

#include <deep/defocus.h>

#include <climits>
#include <cstdint>

namespace deep::detail {

/// The slices of signed CoC that defocus() distinguishes: steps of `slicePx` pixels, or of a
/// fraction `ratio` of the CoC where that is larger (beyond maxRadiusPx the CoC is clamped, so
/// the outer slices are merged).
struct VolumeSlices {
    double slicePx = 0;   ///< 0: no slicing
    double ratio = 0;     ///< 0: steps of slicePx everywhere
    double lensScale = 0; ///< A P: k(z) = A P (1/F - 1/z)
    double focus = 1;
    int linear = INT_MAX; ///< slices [-linear, linear] are steps of slicePx
    int limit = 0;        ///< slice indices are clamped to [-limit, limit]

    VolumeSlices(const DefocusCamera& camera, double slicePx, double maxRadiusPx, double ratio = 0);
    /// Slice of signed CoC scale k (pixels).
    int sliceOfScale(double k) const;
    /// The signed CoC scale where slice j begins.
    double scaleOf(int j) const;
    /// The depth where slice j begins (k(z) = scaleOf(j)), as a float so that every cut agrees.
    float boundary(int j) const;
};

/// Whether sample s is a thick volumetric sample (flags without the hard-surface bit,
/// 0 < Z < ZBack < inf), which sliceVolumes() cuts.
bool sliceable(const DeepImage& image, std::size_t s);

/// Cuts every thick volumetric sample (flags without the hard-surface bit, 0 < Z < ZBack < inf)
/// at the slice boundaries inside it (deep-semantics log law: sample_split.h), then composites
/// front to back the pieces of one pixel that share a slice, flags, mask and UINT values and lie
/// one behind the other, unless a hard surface of the pixel begins strictly inside their joint
/// range (the light in front of it would spread behind it). Other samples are copied, each pixel's
/// first and in their order. `scales` gets one value an output sample: for a piece, the mean signed
/// CoC scale (pixels) of its light (each member's by the log law, the members' weighted by the
/// colour each adds, or by the alpha where there is no colour); NaN for the other samples and for
/// pieces with neither (the defocus takes the CoC of the middle depth). Returns false (and leaves
/// `out` alone) when the image has no sample to cut or merge; `pieces` gets the number of output
/// samples cut from input samples. A pixel whose samples would be cut into more than
/// `maxPiecesPerPixel` pieces (0: no limit) makes it throw Error naming the pixel. `pieces` counts
/// only the pixels of rows [countFrom, countTo) of the image (0 = its first row): the streamed
/// defocus counts each row once.
bool sliceVolumes(const DeepImage& image, const VolumeSlices& slices, int threads,
                  std::uint64_t maxPiecesPerPixel, DeepImage& out, std::vector<float>& scales,
                  std::uint64_t& pieces, std::size_t countFrom = 0, std::size_t countTo = SIZE_MAX);

} // namespace deep::detail
