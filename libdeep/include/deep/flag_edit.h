// Setting and clearing per-sample flags: the matte flag (Nuke's DeepMatte, the paper's deferred
// holdout) and the hard-surface flag (DeepSurfaceType).
//
// These edits are non-destructive: only the flag bit changes, never colour, alpha, depth or mask,
// so clearing a flag restores the image as it was. A matte sample holds out what lies behind it
// and emits nothing when flattened; marking one element matte and merging it with another gives
// the paper's mutual cutout in any merge order. The hard-surface flag switches a sample's alpha
// through [Z, ZBack] from log (volume) to linear interpolation.
//
// Setting a flag on any sample of a legacy image makes hasMasks() true, so the flag channel is
// written (masks stay 0 = whole pixel). Clearing leaves hasMasks() as it is. Multithreaded over
// samples.
#pragma once

#include <deep/deep_image.h>
#include <deep/flags.h>
#include <deep/run_options.h>
#include <deep/selection.h>

#include <cstddef>

namespace deep {

struct FlagEditOptions {
    SampleSelection selection; ///< the samples to edit (default: all)
    int threads = 0;           ///< 0 = all cores
};

/// Sets (`on`) or clears the bits `bits` of the selected samples. Returns how many samples the
/// selection chose.
std::size_t setFlagBits(DeepImage& image, Flags bits, bool on, const FlagEditOptions& options = {});

/// Marks the selected samples matte (flag 0x02), or clears the mark.
inline std::size_t setMatte(DeepImage& image, bool matte, const FlagEditOptions& options = {}) {
    return setFlagBits(image, kFlagMatte, matte, options);
}

/// Marks the selected samples hard surface (flag 0x01, linear interpolation), or volumetric.
inline std::size_t setHardSurface(DeepImage& image, bool hard,
                                  const FlagEditOptions& options = {}) {
    return setFlagBits(image, kFlagHardSurface, hard, options);
}

} // namespace deep
