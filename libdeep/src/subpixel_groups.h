#pragma once
// Partition of a pixel's 64 subpixels into groups that every sample seen so far either covers
// entirely or misses (flatten, holdout): each sample's mask splits the groups it cuts in two.

#include <cstddef>
#include <vector>

#include "deep/mask.h"

namespace deep::detail {

/// Splits every group of `groups` that `m` (an effective mask) covers in part into the part it
/// covers (kept in place) and the rest (appended). A full mask splits nothing.
inline void splitSubpixelGroups(std::vector<Mask>& groups, Mask m) {
    if (m == kMaskFull) return;
    const std::size_t n = groups.size();
    for (std::size_t g = 0; g < n; ++g) {
        const Mask in = groups[g] & m, out = groups[g] & ~m;
        if (in && out) {
            groups[g] = in;
            groups.push_back(out);
        }
    }
}

} // namespace deep::detail
