// The camera samples of a tile and the hits along a pixel's camera rays: what every tile
// renderer starts from.
#pragma once

#include "frame.h"

#include <vector>

namespace render {

/// Ray r of pixel (x, y).
struct PixelRay {
    int x = 0, y = 0, r = 0;
};

/// The camera samples of `tile`'s pixels, row by row, pattern.raysPerPixel() a pixel, into `out`.
void tileCameraSamples(const Frame& frame, const deep::Box2i& tile, std::vector<CameraSample>& out);

/// Every surface crossing (the nearest options.maxHitsPerRay) along the camera ray of each of a
/// pixel's samples (`samples`, raysPerPixel of them) into hits[r], resized to the rays. Counts
/// rays, hits and truncated rays into `stats` when given.
void traceCameraRays(const Frame& frame, const CameraSample* samples,
                     std::vector<std::vector<SurfaceHit>>& hits, RenderStats* stats);

} // namespace render
