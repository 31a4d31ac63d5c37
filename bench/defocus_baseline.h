// The conventional 2D depth of field the deep defocus is compared with (bench only, not the
// library): the flattened image (R, G, B, A, Z) is cut into slices of its circle of confusion,
// each slice is blurred by an anti-aliased disk of its radius, and the slices are composited back
// to front with "over". What a 2D image cannot know (the background behind the foreground) is
// missing, so a blurred foreground edge shows a dark rim or a halo.
#pragma once

#include <deep/defocus.h>
#include <deep/flat_image.h>

namespace bench {

struct SlicedDefocusOptions {
    double sliceWidthPx = 1.0; ///< slices are this wide in signed CoC (pixels), at most maxSlices
    int maxSlices = 64;
    double maxRadiusPx = 32.0;
    int threads = 0;
    /// Fill the holes the missing background leaves: where the result's alpha is below the input
    /// pixel's (or the blurred slices' summed, capped at 1), scale it up to that: the hole takes
    /// the colour of what was blurred into it, as 2D tools hide them.
    bool normalise = false;
};

/// R, G, B, A of `flat` defocused through `camera` by depth slices of its Z channel. Beyond the
/// border the edge pixels repeat (as the deep defocus does).
deep::FlatImage slicedDefocus(const deep::FlatImage& flat, const deep::DefocusCamera& camera,
                              const SlicedDefocusOptions& options = {});

} // namespace bench
