// Bounds on the work one pixel may cost the exact overlap model, so that a small hostile file
// (thousands of mutually overlapping samples in one pixel) costs one clear error, not minutes.
//
// ReadLimits (exr_io.h) bound memory; these bound time. Cutting N mutually overlapping samples
// at every depth boundary gives about N^2 pieces (tidy, holdout), and compositing m overlapping
// hard surfaces exactly costs about m^2 per depth interval (flatten, holdout), so N^3 a pixel.
// At the defaults the worst pixel costs 1-4 s on one core (bench_work_limits; docs/robustness.md),
// where an unlimited one costs minutes; they are far above what renders need (200 mutually
// overlapping volume segments in a pixel cut into ~80,000 pieces).
#pragma once

#include <cstdint>

namespace deep {

struct WorkLimits {
    /// Most pieces the samples of one pixel may be cut into (a sample cut at every front and
    /// back of the pixel's samples that falls inside it; in holdout, times the pixel's subpixel
    /// groups). 0 = no limit.
    std::uint64_t maxPiecesPerPixel = std::uint64_t(1) << 22;
    /// Most compositing steps one pixel may cost: per subpixel group and depth interval, the
    /// active hard surfaces squared plus the active samples (swept groups: 1, plus 2 a sample),
    /// times the slices in numeric mode; docs/robustness.md has the details. 0 = no limit.
    std::uint64_t maxStepsPerPixel = std::uint64_t(1) << 26;
};

} // namespace deep
