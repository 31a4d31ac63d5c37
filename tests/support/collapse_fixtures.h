// Generated inputs for the collapse tests: a deep sample per subpixel hit, as a renderer that
// writes every ray's hits would.
#pragma once

#include <deep/deep_image.h>

#include <cstdint>
#include <string>
#include <vector>

namespace deeptest {

struct DenseOptions {
    int width = 8, height = 8;
    std::uint32_t seed = 1;
    bool volume = true;      ///< a volume slab in front of the surfaces (one segment per subpixel)
    bool textured = true;    ///< surface colour varies per subpixel
    bool flatSurface = true; ///< one untextured surface parallel to the image (merges exactly)
    bool halfChannels = false;
    /// Every sample of a surface, volume or band lies in its own depth band, so no two samples
    /// of one subpixel meet in depth (the premise of the tolerance bound).
    bool layered = false;
};

/// Channels R, G, B, A (FLOAT, or HALF) and a UINT "id" (one per surface, volume 100). Three
/// tilted surfaces with straight edges (partial coverage), some transparent, one opaque
/// background, plus the options' extras. Every sample has a one-bit mask; colour <= alpha.
deep::DeepImage denseImage(const DenseOptions& options);

/// Empty when `out` has the structure collapse() promises for `in`, else the first problem: per
/// pixel the effective masks OR to the input's, and every clustered input sample lies, in each
/// subpixel it covers, within the depth range of an output sample covering that subpixel with
/// the same matte flag.
std::string collapseStructureProblem(const deep::DeepImage& in, const deep::DeepImage& out);

/// A sample of a one-pixel test image.
struct OnePixelSample {
    deep::Mask mask;
    float zf, zb, a, r, g, b;
    deep::Flags flags;
};

/// A 1x1 image of FLOAT R, G, B, A with ZBack and masks holding `samples` in order.
deep::DeepImage onePixel(const std::vector<OnePixelSample>& samples);

} // namespace deeptest
