// Ray visibility, one tile at a time: every hit along each camera ray, shaded where the ray
// crosses the surface (behind the media in front of it), and the media segments of the pixel's
// rays, as the tile's deep samples.
#pragma once

#include "frame.h"
#include "pixel_media.h"
#include "tile_samples.h"

#include <deep/sample_accumulator.h>

#include <vector>

namespace render {

/// Per-thread buffers and counters, reused tile after tile.
struct RayTileScratch {
    TileSamples samples;
    std::vector<CameraSample> cameraSamples;   // the tile's
    std::vector<std::vector<SurfaceHit>> hits; // per ray of the current pixel
    PixelMedia media;
    std::vector<float> values; // one hit's shaded values
    RenderStats stats;         // rays, hits, truncated rays
};

/// Renders `tile` of a ray-mode frame into `out`.
void renderRayTile(const Frame& frame, const Tile& tile, RayTileScratch& scratch,
                   deep::CollapsedTile& out);

} // namespace render
