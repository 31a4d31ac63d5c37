// What a deep image's sample order actually is, as OpenEXR's deepImageState defines it.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

namespace deep {

/// Per-image facts about sample order, measured (not taken from the header).
struct StateReport {
    std::size_t unsortedPixels = 0;    ///< pixels whose samples are not in (Z, ZBack) order
    std::size_t overlappingPixels = 0; ///< pixels with two samples whose depth ranges overlap
                                       ///< or coincide (ignoring masks, as OpenEXR does)
    DeepState state = DeepState::Tidy; ///< the strongest claim that is true
};

/// The strongest claim counts of unsorted and overlapping pixels allow (measureState's rule; a
/// writer adding up the reports of several blocks of rows uses it on the sums).
DeepState strongestState(std::size_t unsortedPixels, std::size_t overlappingPixels);

/// Sorted: increasing Z, ties by increasing ZBack. Non-overlapping: for every pair of samples,
/// one ends at or before the other begins, and no two have the same Z and ZBack. Tidy: both.
/// Multithreaded; `threads` 0 = all cores.
StateReport measureState(const DeepImage& image, const RunOptions& options = {});

} // namespace deep
