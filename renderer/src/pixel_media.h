// The media along the camera rays of one pixel: each ray's segments cut at its surface hits, and
// with the frame's depth grid on, the pixel's grid from all of them (volume_grid.h), on which the
// deep image gets the segments. Per-thread scratch, reused pixel after pixel.
#pragma once

#include "frame.h"

#include <vector>

namespace render {

class PixelMedia {
public:
    /// Integrates the frame's media (which it must have) along the camera ray of each of the
    /// pixel's samples (`samples`, raysPerPixel of them), cut at hits[r], and builds the grid.
    void integrate(const Frame& frame, const CameraSample* samples,
                   const std::vector<std::vector<SurfaceHit>>& hits);
    /// Ray r's own segments, front to back (what lies in front of its surfaces).
    const std::vector<VolumeSegment>& raySegments(int r) const { return rays_[std::size_t(r)]; }
    /// Ray r's segments as deep samples: on the pixel's grid when it has one (binned with the
    /// ray's first opaque hit among `hits`, the ray's hits), else its own.
    const std::vector<VolumeSegment>& deepSegments(const Scene& scene, int r,
                                                   const std::vector<SurfaceHit>& hits);

private:
    std::vector<std::vector<VolumeSegment>> rays_;
    std::vector<float> cuts_, depths_, grid_;
    std::vector<VolumeSegment> binned_;
};

} // namespace render
