// Volume segments on a depth grid shared by the rays of one pixel, so that the collapse can merge
// them across rays (docs/volumes.md, "One depth grid a pixel").
//
// Each camera ray's media segments are cut where that ray's lights change visibility and at its
// own surface hits, so no two rays of a pixel have segments with the same depths, and the
// collapse's layering rule (collapse.h) keeps every one apart: about 2 segments a ray, 120 deep
// samples a pixel with 64 rays (fog_spot.json). Worse, a surface inside the fog cannot merge
// across rays either, since every ray's fog ends exactly at its own hit.
//
// The grid: the depths of every surface hit and every segment end of every ray of the pixel,
// sorted, are chained where consecutive ones are within `tolerance` times their depth (the
// collapse's depth tolerance), and every chain [lo, hi] padded by `pad` times its depth on both
// sides is an *event bin*; the stretches between event bins are *gap bins*. Every ray's segments
// are split at the bin boundaries by the log law (the split flatten itself applies: the parts
// composited give the segment back) and the parts in one bin are composited front to back into
// one deep sample:
//   - gap bin: over the part of the bin the ray's media cover. No surface and no segment end of
//     any ray lies in a gap bin, so its samples from all the rays have the same depths wherever
//     the medium fills the bin, and each is a log-law part of one segment of its ray: an element
//     merged into it later splits it exactly as it would have split that segment.
//   - event bin: stretched over the whole bin [lo, hi], so that every surface hit of the chain lies
//     strictly inside every ray's sample there (they "meet", which the layering rule allows). The
//     flatten then splits the sample at the surface by the log law; where the ray's first opaque
//     hit t* is in the bin, the sample's alpha and colour are chosen so that the log-law part in
//     front of t* is exactly the ray's own fog in front of t* (what lies behind is hidden).
// The ray's flatten is therefore unchanged, to float rounding, except around translucent
// surfaces inside an event bin (log-law share of a thin bin) and in reyes mode, where the
// micropolygon surfaces sit at their facet depths, not at the ray's hits.
#pragma once

#include "volume.h"

#include <vector>

namespace render {

struct VolumeGridOptions {
    float tolerance = 0.01f; ///< chain surface depths within this fraction of the depth
    float pad = 0.0025f;     ///< event bins reach this fraction of the depth beyond their chain
};

/// The pixel's bin boundaries from the depths of all its rays' surface hits and segment ends
/// (`depths` is sorted in place): lo0, hi0, lo1, hi1, ... (event bin k = [lo_k, hi_k]; gap bins
/// between), into `out`.
void pixelDepthGrid(std::vector<float>& depths, const VolumeGridOptions& options,
                    std::vector<float>& out);

/// One ray's segments (cut at its surface hits, which must be among the depths the grid was built
/// from) as one segment per bin, into `out` (cleared first). `firstOpaque` is the depth of the
/// ray's first opaque surface hit (+inf for none). A bin's segment takes the medium with the
/// largest optical depth in it, and the `behind` of its last part.
void binSegments(const std::vector<VolumeSegment>& segments, const std::vector<float>& grid,
                 float firstOpaque, std::vector<VolumeSegment>& out);

} // namespace render
