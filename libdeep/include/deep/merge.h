// Merging deep images (Nuke's DeepMerge): every sample of every input, in one image.
//
// The result's data window is the union of the inputs' data windows and its display window the
// union of their display windows (inputs with an empty data window add nothing). Its channels are
// the union of the inputs' channels by name, in name order; a channel an input lacks reads as 0
// in that input's samples. A channel's type is the widest the inputs give it (FLOAT over HALF);
// a channel that is UINT in one input and HALF/FLOAT in another is an Error. Every sample is kept
// with its mask, flags, depth and values: nothing is split, combined or culled (ask for `tidy`).
//
// Order independence: each pixel's samples are sorted by Z, then ZBack, then flags, mask and the
// channel values in channel order, every key compared by its bits (a total order, so NaNs and
// -0 have a place). Any permutation of the inputs therefore gives bit-identical samples; only
// header attributes, taken from the first input, depend on the order. The result has masks or
// ZBack when any input has them, and claims DeepState::Sorted (with `tidy`, what tidy() measures).
//
// Merging is how the paper's deferred holdout is used: mark one input matte (flag_edit.h), merge,
// flatten: each element is cut out by the other, in any order.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>
#include <deep/work_limits.h>

#include <vector>

namespace deep {

struct MergeOptions {
    bool tidy = false; ///< make the result tidy with deep::tidy (tidy.h): overlaps split,
                       ///< mergeable coincident samples combined, sorted
    int threads = 0;   ///< 0 = all cores
    ProgressCallback progress; ///< in rows, then the tidy's row blocks (run_options.h)
    WorkLimits limits; ///< for the tidy step
};

/// Merges `inputs` (at least one, none null). Multithreaded over rows: counts first, allocates
/// once, fills; time is linear in the samples where the inputs' pixels are in order (merged, not
/// sorted), plus a sort of any that are not. Identical bits for any thread count.
DeepImage merge(const std::vector<const DeepImage*>& inputs, const MergeOptions& options = {});

} // namespace deep
