#include "camera_rays.h"

namespace render {

void tileCameraSamples(const Frame& frame, const deep::Box2i& tile,
                       std::vector<CameraSample>& out) {
    const std::size_t rays = std::size_t(frame.pattern.raysPerPixel());
    out.resize(std::size_t(tile.max.x - tile.min.x + 1) * std::size_t(tile.max.y - tile.min.y + 1) *
               rays);
    const bool lens = frame.camera.hasLens();
    CameraSample* at = out.data();
    for (int y = tile.min.y; y <= tile.max.y; ++y)
        for (int x = tile.min.x; x <= tile.max.x; ++x, at += rays)
            frame.pattern.pixel(x, y, lens, at);
}

void traceCameraRays(const Frame& frame, const CameraSample* samples,
                     std::vector<std::vector<SurfaceHit>>& hits, RenderStats* stats) {
    const int rays = frame.pattern.raysPerPixel();
    const float nearDepth = float(frame.scene.camera.nearDepth),
                farDepth = float(frame.scene.camera.farDepth);
    hits.resize(std::size_t(rays));
    for (int r = 0; r < rays; ++r) {
        const CameraSample& s = samples[r];
        const Ray ray = frame.camera.ray(s.x, s.y, s.lensX, s.lensY);
        std::vector<SurfaceHit>& rayHits = hits[std::size_t(r)];
        const std::size_t found =
            frame.tracer->allHits(ray.origin, ray.direction, nearDepth, farDepth, s.time,
                                  frame.options.maxHitsPerRay, rayHits);
        if (!stats) continue;
        ++stats->rays;
        stats->hits += rayHits.size();
        if (found > rayHits.size()) ++stats->truncatedRays;
    }
}

} // namespace render
