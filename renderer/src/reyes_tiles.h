// Micropolygon visibility, one tile at a time: the frame's split patches bucketed to the tile are
// diced, shaded and sampled (micropolygons.h); media segments come from camera rays traced for
// their surface crossings, which cut the segments. All go into the tile's deep samples.
#pragma once

#include "frame.h"
#include "micropolygons.h"
#include "pixel_media.h"
#include "tile_samples.h"

#include <deep/sample_accumulator.h>

#include <vector>

namespace render {

/// Per-thread buffers and counters, reused tile after tile.
struct ReyesTileScratch {
    TileSamples samples;
    std::vector<CameraSample> cameraSamples;   // the tile's
    MicropolygonRenderer::Scratch dice;        // with the micropolygon counters
    std::vector<std::vector<SurfaceHit>> hits; // media: per ray of the current pixel
    PixelMedia media;
};

/// Renders `tile` of a micropolygon-mode frame into `out`.
void renderReyesTile(const Frame& frame, const Tile& tile, ReyesTileScratch& scratch,
                     deep::CollapsedTile& out);

} // namespace render
