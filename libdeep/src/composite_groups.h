// Every subpixel group of one pixel in one pass over the pixel's depth boundaries, for pixels
// whose thick samples are all log volumes covering the whole pixel (only point samples have
// partial masks, as in renders whose hard surfaces are points). Internal to the library.
#pragma once

#include "composite_kernel.h"
#include "composite_parts.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace deep::detail {

/// Buffers of compositeGroups(), reused from pixel to pixel.
struct GroupScratch {
    std::vector<double> rate, litRate, emission, sums, pieceAlpha, pieceColor;
    std::vector<std::uint8_t> pieceKind;
    std::vector<std::uint32_t> active, points;
    std::vector<std::uint64_t> touched;
    std::vector<Accum> acc;
};

/// Above this many samples a pixel keeps the per-group kernel (compositeGroups() recomputes its
/// running sums over the active volumes at each boundary: O(boundaries x active)).
constexpr std::size_t kGroupsMaxSamples = 64;

/// True when compositeGroups() takes set[0..count): every thick sample (zb > zf) is a log
/// volume (not hard) whose mask is kMaskFull.
bool groupsShareVolumes(const SampleSet& set, const std::uint64_t* masks, std::size_t count);

/// composite() in analytic mode of each group g (the samples among 0..count-1 of `set`, sorted
/// by (zf, zb), whose mask meets groups[g]; the groups partition the 64 subpixels), for a set where
/// groupsShareVolumes() holds. One pass over the merged fronts and backs of all the samples:
/// the active volumes' rates and emissions are summed once a boundary, each interval's exp(-S)
/// and its integral are shared by every group, and a group's points are composited at their
/// depth (coincident ones by the merge rule), each group with its own transmittance. The
/// results agree with composite() per group to rounding (a group's interval split at another
/// group's point, rates summed per unit depth). Writes colorCount values per group to
/// colorOut[g * colorCount], and results[g]. Adds the work done to kernel.steps but never
/// checks kernel.stepLimit: the caller takes it only where the limit cannot be reached.
void compositeGroups(const SampleSet& set, const std::uint64_t* masks, std::size_t count,
                     const std::uint64_t* groups, std::size_t groupCount, double* colorOut,
                     CompositeResult* results, KernelScratch& kernel, GroupScratch& scratch);

} // namespace deep::detail
