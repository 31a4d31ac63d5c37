// Cropping a deep image by a pixel box or by a depth range (Nuke's DeepCrop).
//
// Both keep every surviving sample's mask, flags and channels (ids and unknown channels
// included) bit for bit, except for the alpha and colour of volume samples that a depth
// boundary cuts, which follow the split rule of sample_split.h. Sample order within a pixel is
// kept. Multithreaded; identical bits for any thread count.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

namespace deep {

/// The part of `image` inside `box` (inclusive, like every Box2i): the data window becomes the
/// intersection of the two, samples of pixels outside are dropped, the display window and
/// header are kept. Throws Error when the box does not overlap the data window.
DeepImage cropBox(const DeepImage& image, const Box2i& box, const RunOptions& options = {});

struct CropDepthOptions {
    /// Keep what lies outside [near, far] instead (see cropDepth).
    bool keepOutside = false;
    int threads = 0; ///< 0 = all cores
};

/// Keeps the samples inside the depth range [near, far] (both ends inclusive), or with
/// `keepOutside` the samples outside it. A point sample (ZBack == Z) is inside when
/// near <= Z <= far and outside otherwise. A volume sample is inside by the part of [Z, ZBack]
/// that overlaps [near, far] with positive length: a volume that straddles a boundary is split
/// there (its kept part gets new Z / ZBack and the split alpha and colour), one that only touches
/// the range is not inside. With `keepOutside` a volume reaching both sides keeps two parts, in
/// front of near and behind far, each with the alpha it has on its own. Colour channels scale by
/// the factor of their own alpha channel (R by AR when present, else A); a colour channel with
/// no alpha in the image is pure emission and scales by the fraction of depth kept. The data
/// window, display window and header are kept, and so is the state() claim, except that Sorted
/// becomes Messy (clipping overlapping samples can reorder them: [0,10], [1,3] cut at 2 give
/// [2,10], [2,3]); non-overlapping and tidy images stay so. Throws Error when near > far or either
/// is NaN.
DeepImage cropDepth(const DeepImage& image, float near, float far,
                    const CropDepthOptions& options = {});

} // namespace deep
