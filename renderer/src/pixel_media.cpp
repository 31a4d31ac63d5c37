#include "pixel_media.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace render {
namespace {

float firstOpaqueHit(const Scene& scene, const std::vector<SurfaceHit>& hits) {
    for (const SurfaceHit& h : hits)
        if (scene.objects[std::size_t(h.object)].material.opacity >= 1.0) return h.t;
    return HUGE_VALF;
}

} // namespace

void PixelMedia::integrate(const Frame& frame, const CameraSample* samples,
                           const std::vector<std::vector<SurfaceHit>>& hits) {
    const int rays = frame.pattern.raysPerPixel();
    const Camera& camera = frame.scene.camera;
    const bool gridOn = bool(frame.volumeGrid);
    grid_.clear();
    rays_.resize(std::size_t(rays));
    depths_.clear();
    for (int r = 0; r < rays; ++r) {
        const CameraSample& s = samples[r];
        const Ray ray = frame.camera.ray(s.x, s.y, s.lensX, s.lensY);
        const std::vector<SurfaceHit>& rayHits = hits[std::size_t(r)];
        std::vector<VolumeSegment>& segments = rays_[std::size_t(r)];
        cuts_.clear();
        for (const SurfaceHit& h : rayHits) cuts_.push_back(h.t);
        frame.volumes->integrate(ray.origin, ray.direction, float(camera.nearDepth),
                                 float(camera.farDepth), s.time, cuts_, segments);
        if (!gridOn) continue;
        // A ray's depths repeat (segments are cut at its hits and at one another's ends) and a
        // repeated depth changes no chain of the grid, so each ray gives each depth once.
        const std::size_t first = depths_.size();
        for (const SurfaceHit& h : rayHits) depths_.push_back(h.t);
        for (const VolumeSegment& v : segments) {
            depths_.push_back(v.tFront);
            depths_.push_back(v.tBack);
        }
        std::sort(depths_.begin() + std::ptrdiff_t(first), depths_.end());
        depths_.erase(std::unique(depths_.begin() + std::ptrdiff_t(first), depths_.end()),
                      depths_.end());
    }
    if (gridOn) pixelDepthGrid(depths_, *frame.volumeGrid, grid_);
}

const std::vector<VolumeSegment>& PixelMedia::deepSegments(const Scene& scene, int r,
                                                           const std::vector<SurfaceHit>& hits) {
    if (grid_.empty()) return rays_[std::size_t(r)];
    binSegments(rays_[std::size_t(r)], grid_, firstOpaqueHit(scene, hits), binned_);
    return binned_;
}

} // namespace render
