// renderFlat's tiles: every camera ray's hits and media segments composited front to back
// ("over", mattes holding out), the rays of a pixel averaged (box filter).
#pragma once

#include "frame.h"
#include "pixel_media.h"

#include <deep/flat_image.h>

#include <vector>

namespace render {

/// Per-thread buffers and counters, reused tile after tile.
struct FlatTileScratch {
    std::vector<CameraSample> cameraSamples;   // the tile's
    std::vector<std::vector<SurfaceHit>> hits; // per ray of the current pixel
    PixelMedia media;
    std::vector<float> values; // one hit's shaded values
    RenderStats stats;         // rays, hits, truncated rays
};

/// Renders `tile` of a FlatReference frame into its pixels of `image` (R, G, B, A).
void renderFlatTile(const Frame& frame, const Tile& tile, FlatTileScratch& scratch,
                    deep::FlatImage& image);

} // namespace render
