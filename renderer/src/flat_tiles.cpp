#include "flat_tiles.h"

#include "camera_rays.h"

#include <cmath>

namespace render {
namespace {

// Ray r of the pixel composited: R, G, B, A into c.
void compositeRay(const Frame& frame, const PixelRay& pr, const CameraSample& s,
                  FlatTileScratch& sc, double c[4]) {
    static const std::vector<VolumeSegment> noSegments;
    const Ray ray = frame.camera.ray(s.x, s.y, s.lensX, s.lensY);
    const std::vector<SurfaceHit>& hits = sc.hits[std::size_t(pr.r)];
    const std::vector<VolumeSegment>& segments =
        frame.volumes ? sc.media.raySegments(pr.r) : noSegments;
    const glm::vec3 toCamera = -glm::normalize(ray.direction);
    double transmit = 1;
    std::size_t next = 0;
    glm::vec3 behind(1.0f);
    auto addSegmentsBefore = [&](float t) { // media segments ending by t, front to back
        while (next < segments.size() && segments[next].tBack <= t) {
            const VolumeSegment& v = segments[next++];
            for (int k = 0; k < 3; ++k) c[k] += transmit * v.color[k];
            c[3] += transmit * v.alpha;
            transmit *= 1.0 - v.alpha;
            behind = v.behind;
        }
    };
    for (std::size_t k = 0; k < hits.size(); ++k) { // sorted near to far: "over"
        const SurfaceHit& h = hits[k];
        addSegmentsBefore(h.t);
        ShadingPoint sp{ray.origin + ray.direction * h.t, h.normal, toCamera, h.object};
        sp.time = s.time;
        sp.seed = hash4(std::uint32_t(pr.x), std::uint32_t(pr.y), std::uint32_t(pr.r),
                        std::uint32_t(k) ^ frame.options.seed);
        const double a = frame.shader->shade(sp, sc.values.data());
        if (!frame.scene.objects[std::size_t(h.object)].matte) {
            for (int q = 0; q < 3; ++q) c[q] += transmit * sc.values[std::size_t(q)] * behind[q];
            c[3] += transmit * a;
        }
        transmit *= 1.0 - a;
    }
    addSegmentsBefore(HUGE_VALF);
}

} // namespace

void renderFlatTile(const Frame& frame, const Tile& tile, FlatTileScratch& sc,
                    deep::FlatImage& image) {
    sc.values.resize(std::size_t(frame.layout.valueCount));
    tileCameraSamples(frame, tile.pixels, sc.cameraSamples);
    const int rays = frame.pattern.raysPerPixel();
    const CameraSample* samples = sc.cameraSamples.data();
    for (int y = tile.pixels.min.y; y <= tile.pixels.max.y; ++y)
        for (int x = tile.pixels.min.x; x <= tile.pixels.max.x; ++x, samples += rays) {
            traceCameraRays(frame, samples, sc.hits, &sc.stats);
            if (frame.volumes) sc.media.integrate(frame, samples, sc.hits);
            double sum[4] = {0, 0, 0, 0};
            for (int r = 0; r < rays; ++r) {
                double c[4] = {0, 0, 0, 0};
                compositeRay(frame, {x, y, r}, samples[r], sc, c);
                for (int k = 0; k < 4; ++k) sum[k] += c[k];
            }
            for (int k = 0; k < 4; ++k) image.at(k, x, y) = float(sum[k] / rays);
        }
}

} // namespace render
