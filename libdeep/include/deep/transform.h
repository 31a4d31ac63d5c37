// 2D affine transforms of deep images (Nuke's DeepTransform), resampling subpixel masks.
//
// Coordinates: continuous pixel coordinates of the image's (EXR) space, y down; pixel (x, y)
// covers [x, x+1) x [y, y+1), its centre is (x + 0.5, y + 0.5), and subpixel (sx, sy) of it
// (mask bit sy * 8 + sx, sy counted from the bottom, see mask.h) has its centre at
// (x + (sx + 0.5) / 8, y + 1 - (sy + 0.5) / 8). The matrix maps input to output:
// output = M * input, that is x' = a x + b y + c, y' = d x + e y + f.
//
// Resampling is output driven: every output subpixel maps its centre (Nearest) or a k x k grid
// of points inside it (Box) back through the inverse matrix and takes the samples of the input
// pixel it lands in whose mask covers the input subpixel it lands in. Each input sample then
// becomes, in each output pixel it reaches, one sample whose mask is the set of output
// subpixels it covers. Depth, channel values (ids and unknown channels included) and flags are
// copied bit for bit; only the mask changes, and in Box mode the partial-coverage flags (below).
// Consequences:
// - An integer translation moves samples bit for bit (a mask of 0 stays 0) and is undone by the
//   opposite translation exactly.
// - A translation by multiples of 1/8 pixel shifts mask bits exactly; the bits that cross a pixel
//   edge go to the neighbour, so one sample can split into up to 4 output pixels. Fragments of
//   one sample that meet again in a pixel (the opposite translation) are joined back into one
//   sample, so this is also undone exactly (except that a split sample of mask 0 comes back
//   with the full mask: the same coverage).
// - Rotations by multiples of 90 degrees about a pixel centre or corner and mirrorings map
//   subpixels to subpixels exactly.
// - Any other transform point-samples the masks: with Nearest each output subpixel takes the
//   input subpixel under its centre, so an edge moves by up to half an input subpixel.
//
// Box filter: an output subpixel only partly covered by an input sample (h of its k^2 points)
// gets a fragment of that sample with the additive flag (0x04) and the partial-coverage count
// n = 256 h / k^2 in bits 0xFF00 (flags.h); alpha and colour are left as they are, the weight is
// applied when flattening (docs/flatten.md: additive fragments with the same depth range and kind
// in one subpixel sum). A fragment of an already partial sample multiplies the two weights (the
// count rounded to the nearest 1/256, at least 1). See docs/transform.md for what this costs and
// where it is worse than Nearest.
//
// Output: data window = the input data window's transformed bounding box (rounded out to whole
// pixels), same display window, channels and header. In a pixel fed by a single input pixel the
// samples keep their input order; a pixel fed by several gets their samples stably sorted by
// (Z, ZBack), then bit-identical samples with disjoint masks are joined (masks OR'd). The result
// claims the state it measures. Multithreaded by output rows; identical bits for any thread count.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

namespace deep {

/// x' = a x + b y + c, y' = d x + e y + f (pixel coordinates, y down).
struct Affine2D {
    double a = 1, b = 0, c = 0;
    double d = 0, e = 1, f = 0;

    static Affine2D translate(double tx, double ty);
    /// Scale by (sx, sy) about the point (cx, cy).
    static Affine2D scale(double sx, double sy, double cx, double cy);
    /// Rotation by `degrees`, counter-clockwise as seen on screen (y down), about (cx, cy).
    /// Multiples of 90 degrees use exact 0 and +-1 entries.
    static Affine2D rotate(double degrees, double cx, double cy);
    /// The transform that applies `first`, then this one.
    Affine2D after(const Affine2D& first) const;
    double determinant() const { return a * e - b * d; }
    /// Throws Error when the matrix is singular or not finite.
    Affine2D inverse() const;
};

enum class TransformFilter {
    Nearest, ///< each output subpixel takes what lies under its centre (exact masks, default)
    Box,     ///< each output subpixel's coverage by area, k x k points (partial-coverage flags)
};

/// Parses "nearest" or "box"; throws Error otherwise.
TransformFilter parseTransformFilter(const std::string& name);
const char* toString(TransformFilter f);

struct TransformOptions {
    TransformFilter filter = TransformFilter::Nearest;
    /// Box: points per output subpixel side, 1, 2, 4, 8 or 16 (so counts are exact in 1/256).
    int boxPoints = 4;
    int threads = 0;           ///< 0 = all cores
    ProgressCallback progress; ///< in row blocks of the output (run_options.h)
    /// Refuse (Error) an output data window larger than this many pixels.
    std::uint64_t maxPixels = 1ull << 30;
};

/// The pixel box covered by `window` (inclusive) after `m`, rounded out to whole pixels. Empty
/// for an empty window.
Box2i transformedWindow(const Box2i& window, const Affine2D& m);

/// Transforms `image` by `m` (output = m * input). Throws Error for a singular or non-finite
/// matrix, a bad boxPoints or an output over maxPixels.
DeepImage transform(const DeepImage& image, const Affine2D& m,
                    const TransformOptions& options = {});

} // namespace deep
