#include "ray_tiles.h"

#include "camera_rays.h"

namespace render {
namespace {

// Ray r of the pixel: its hits (sc.hits[r]) shaded, each behind the chromatic extinction of the
// media in front of it, then its media segments.
void shadeRay(const Frame& frame, const PixelRay& pr, const CameraSample& s, RayTileScratch& sc) {
    static const std::vector<VolumeSegment> noSegments;
    const Ray ray = frame.camera.ray(s.x, s.y, s.lensX, s.lensY);
    const std::vector<SurfaceHit>& hits = sc.hits[std::size_t(pr.r)];
    const std::vector<VolumeSegment>& segments =
        frame.volumes ? sc.media.raySegments(pr.r) : noSegments;
    const SampleSite at{pr.x, pr.y, s.mask};
    const glm::vec3 toCamera = -glm::normalize(ray.direction);
    std::size_t next = 0;
    glm::vec3 behind(1.0f);
    for (std::size_t k = 0; k < hits.size(); ++k) {
        const SurfaceHit& h = hits[k];
        while (next < segments.size() && segments[next].tBack <= h.t)
            behind = segments[next++].behind;
        ShadingPoint sp{ray.origin + ray.direction * h.t, h.normal, toCamera, h.object};
        sp.time = s.time;
        sp.seed = hash4(std::uint32_t(pr.x), std::uint32_t(pr.y), std::uint32_t(pr.r),
                        std::uint32_t(k) ^ frame.options.seed);
        if (frame.hbao) sp.ao = aoUnderMask(frame.hbao->buffer, frame.hbao->ao, pr.x, pr.y, s.mask);
        SurfaceSample sample;
        sample.depth = h.t;
        sample.alpha = frame.shader->shade(sp, sc.values.data());
        if (behind != glm::vec3(1.0f)) // chromatic media in front: the extinction one alpha
                                       // cannot carry
            for (int c = 0; c < 3; ++c) sc.values[std::size_t(c)] *= behind[c];
        sample.values = sc.values.data();
        sample.normal = h.normal;
        sc.samples.addSurface(at, h.object, sample);
    }
    if (frame.volumes) sc.samples.addVolume(at, sc.media.deepSegments(frame.scene, pr.r, hits));
}

} // namespace

void renderRayTile(const Frame& frame, const Tile& tile, RayTileScratch& sc,
                   deep::CollapsedTile& out) {
    // Pixels in row order, each pixel's hits together: collapsed as the next pixel starts.
    sc.samples.start(frame.scene, frame.layout, frame.options, tile.pixels,
                     deep::HitOrder::PixelByPixel);
    sc.values.resize(std::size_t(frame.layout.valueCount));
    tileCameraSamples(frame, tile.pixels, sc.cameraSamples);
    const int rays = frame.pattern.raysPerPixel();
    const CameraSample* samples = sc.cameraSamples.data();
    for (int y = tile.pixels.min.y; y <= tile.pixels.max.y; ++y)
        for (int x = tile.pixels.min.x; x <= tile.pixels.max.x; ++x, samples += rays) {
            traceCameraRays(frame, samples, sc.hits, &sc.stats);
            if (frame.volumes) sc.media.integrate(frame, samples, sc.hits);
            for (int r = 0; r < rays; ++r) shadeRay(frame, {x, y, r}, samples[r], sc);
        }
    sc.samples.collapse(out);
}

} // namespace render
