// Flattening a deep image to a flat one, per subpixel, as deep-semantics sections 2 to 4 define.
//
// Each of the 64 subpixels composites the samples that cover it (a mask of 0 covers all) with the
// exact overlap model: samples whose depth ranges overlap attenuate each other continuously; hard
// surfaces (flag 0x01) interpolate alpha linearly through [Z, ZBack], volumes logarithmically.
// Matte samples (0x02) hold out what lies behind them and emit nothing. The pixel is the filtered
// sum of its subpixels. Input samples may be in any order and may overlap. NaN or infinite
// values and alpha outside [0, 1] are sanitised (see FlattenStats and docs/robustness.md) rather
// than poisoning a pixel; a flattened value beyond the float range saturates at +-FLT_MAX.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <cstddef>
#include <string>
#include <vector>

namespace deep {

enum class FlattenMode {
    Analytic, ///< closed form per depth interval (the default, exact)
    Numeric,  ///< each interval cut into `steps` slices and composited (OpenDCX's way)
};

enum class PixelFilter {
    Box,            ///< the pixel's own 64 subpixels, equally weighted (OpenDCX's behaviour)
    Gaussian,       ///< default width 3 pixels (sigma = width / 6)
    BlackmanHarris, ///< default width 3 pixels
    Mitchell,       ///< Mitchell-Netravali B = C = 1/3, default width 4 pixels
};

struct FlattenOptions {
    FlattenMode mode = FlattenMode::Analytic;
    int steps = 4; ///< slices per depth interval in Numeric mode (>= 1)
    PixelFilter filter = PixelFilter::Box;
    float filterWidth = 0.0f; ///< filter diameter in pixels; 0 = the filter's default
    /// Channels to output, in order; empty = every Color and Alpha channel of the input.
    std::vector<std::string> channels;
    bool depth = true; ///< add a "Z" channel (see flatten() for the rule)
    /// Legacy OpenEXR 2.0 flatten: masks and flags are ignored (every sample covers the whole
    /// pixel and is volumetric, mattes composite like colour). For comparisons only.
    bool legacy = false;
    int threads = 0;           ///< 0 = all cores
    ProgressCallback progress; ///< in rows (run_options.h)
    /// Per-pixel work bound: a pixel whose overlapping samples would cost more compositing steps
    /// makes flatten throw Error naming the pixel (work_limits.h).
    WorkLimits limits;
};

/// What flattening had to repair, so nothing is sanitised silently.
struct FlattenStats {
    std::size_t samples = 0;         ///< samples read
    std::size_t nonFiniteValues = 0; ///< NaN or infinite colour/alpha values, treated as 0
    std::size_t alphaClamped = 0;    ///< alpha < 0 or > 1, clamped to [0, 1]
    std::size_t badDepths = 0;       ///< NaN depth or a front at -inf (sample dropped), ZBack < Z
                                     ///< (swapped), infinite ZBack behind a finite Z (a point at Z)
};

/// Flattens `image`. The output keeps the data and display windows and has the requested
/// channels plus, with `depth`, "Z": the front depth of the nearest sample that adds alpha to
/// some subpixel where it is visible (transmittance in front of it > 0); +inf where none does.
/// Pixels where every mask is 0 or full are flattened once, not 64 times; subpixels that see the
/// same samples are flattened once. Multithreaded over rows; identical bits for any thread count.
FlatImage flatten(const DeepImage& image, const FlattenOptions& options = {},
                  FlattenStats* stats = nullptr);

/// The channels flatten(image, options) outputs, in order (the requested ones, then "Z").
/// Throws Error as flatten() does for a requested channel the image lacks.
std::vector<std::string> flattenChannelNames(const DeepImage& image,
                                             const FlattenOptions& options = {});

} // namespace deep
