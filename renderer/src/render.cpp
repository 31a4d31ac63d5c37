#include "render.h"

#include "camera_model.h"
#include "micropolygons.h"
#include "ray_tracer.h"
#include "sample_pattern.h"
#include "shadow_map.h"
#include "volume.h"
#include "volume_grid.h"
#include "world_geometry.h"

#include <deep/error.h>
#include <deep/merge.h>
#include <deep/sample_accumulator.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <optional>

namespace render {

deep::CollapseOptions RenderOptions::defaultCollapse() {
    deep::CollapseOptions o = deep::CollapseOptions::recommended();
    o.byId = true;
    // No sample limit: it merges hidden surfaces across depth gaps (a box's front and back faces),
    // which is free for this element alone but wrong once another element is merged in between.
    o.maxSamples = 0;
    return o;
}

deep::CollapseOptions RenderOptions::exactCollapse() {
    deep::CollapseOptions o = deep::CollapseOptions::exact();
    o.byId = true;
    return o;
}

deep::Box2i renderWindow(const Scene& scene, const RenderOptions& options) {
    const deep::Box2i frame(Imath::V2i(0, 0),
                            Imath::V2i(scene.camera.width - 1, scene.camera.height - 1));
    if (!options.crop) return frame;
    const deep::Box2i& c = *options.crop;
    if (c.isEmpty() || c.min.x < 0 || c.min.y < 0 || c.max.x > frame.max.x || c.max.y > frame.max.y)
        throw deep::Error("crop " + std::to_string(c.min.x) + "," + std::to_string(c.min.y) + "," +
                          std::to_string(c.max.x) + "," + std::to_string(c.max.y) +
                          " is not inside the " + std::to_string(scene.camera.width) + "x" +
                          std::to_string(scene.camera.height) + " frame");
    return c;
}

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

struct TileGrid {
    deep::Box2i window;
    int size, countX, countY;
    TileGrid(const deep::Box2i& w, int s)
        : window(w), size(s), countX((w.max.x - w.min.x + s) / s),
          countY((w.max.y - w.min.y + s) / s) {}
    std::size_t count() const { return std::size_t(countX) * std::size_t(countY); }
    deep::Box2i tile(int tx, int ty) const {
        const Imath::V2i lo(window.min.x + tx * size, window.min.y + ty * size);
        return {lo, Imath::V2i(std::min(window.max.x, lo.x + size - 1),
                               std::min(window.max.y, lo.y + size - 1))};
    }
};

// Per-thread state: buffers reused tile after tile.
struct Worker {
    std::optional<deep::TileAccumulator> acc;
    std::vector<CameraSample> samples;
    std::vector<SurfaceHit> hits;
    std::vector<float> values;
    MicropolygonRenderer::Scratch scratch;
    RenderStats stats;
    MicropolygonStats mp;
    std::vector<float> cuts, volumeValues;
    std::vector<VolumeSegment> segments, binned;
    std::vector<SurfaceHit> cutHits;
    std::vector<std::vector<SurfaceHit>> pixelHits;        // per ray of the current pixel
    std::vector<std::vector<VolumeSegment>> pixelSegments; // per ray of the current pixel
    std::vector<float> depths, grid;                       // the pixel's depth grid (volume_grid.h)
};

// The media segments of every ray of a pixel (cut at its hits, w.pixelHits) into
// w.pixelSegments and, with the grid on, the pixel's depth grid from all their hits and segment
// ends (w.grid; empty when off).
void pixelVolumes(const VolumeIntegrator* vol, const VolumeGridOptions* grid, const Scene& scene,
                  const CameraModel& cam, const CameraSample* samples, int rays, Worker& w) {
    w.grid.clear();
    if (!vol) return;
    w.pixelSegments.resize(std::size_t(rays));
    w.depths.clear();
    for (int r = 0; r < rays; ++r) {
        const CameraSample& s = samples[r];
        const Ray ray = cam.ray(s.x, s.y, s.lensX, s.lensY);
        const std::vector<SurfaceHit>& hits = w.pixelHits[std::size_t(r)];
        std::vector<VolumeSegment>& segments = w.pixelSegments[std::size_t(r)];
        w.cuts.clear();
        for (const SurfaceHit& h : hits) w.cuts.push_back(h.t);
        vol->integrate(ray.origin, ray.direction, float(scene.camera.nearDepth),
                       float(scene.camera.farDepth), s.time, w.cuts, segments);
        if (!grid) continue;
        for (const SurfaceHit& h : hits) w.depths.push_back(h.t);
        for (const VolumeSegment& v : segments) {
            w.depths.push_back(v.tFront);
            w.depths.push_back(v.tBack);
        }
    }
    if (grid) pixelDepthGrid(w.depths, *grid, w.grid);
}

float firstOpaqueHit(const Scene& scene, const std::vector<SurfaceHit>& hits) {
    for (const SurfaceHit& h : hits)
        if (scene.objects[std::size_t(h.object)].material.opacity >= 1.0) return h.t;
    return HUGE_VALF;
}

// The media segments along a camera ray, cut at its surface hits (w.hits, sorted).
void volumeSegments(const VolumeIntegrator* vol, const Scene& scene, const Ray& ray, float time,
                    Worker& w) {
    w.segments.clear();
    if (!vol) return;
    w.cuts.clear();
    for (const SurfaceHit& h : w.hits) w.cuts.push_back(h.t);
    vol->integrate(ray.origin, ray.direction, float(scene.camera.nearDepth),
                   float(scene.camera.farDepth), time, w.cuts, w.segments);
}

// The ray's volume segments (w.segments; on the pixel's grid when it has one) as deep samples:
// flags 0 (log interpolation), full coverage of the sample's mask.
void addVolumeHits(const Scene& scene, const OutputLayout& layout, bool volumeAov, int x, int y,
                   deep::Mask mask, Worker& w) {
    const std::vector<VolumeSegment>* segments = &w.segments;
    if (!w.grid.empty()) {
        binSegments(w.segments, w.grid, firstOpaqueHit(scene, w.hits), w.binned);
        segments = &w.binned;
    }
    for (const VolumeSegment& v : *segments) {
        w.volumeValues.assign(std::size_t(layout.valueCount), 0.0f);
        for (int k = 0; k < 3; ++k) w.volumeValues[std::size_t(k)] = v.color[k];
        if (volumeAov)
            for (int k = 0; k < 3; ++k)
                w.volumeValues[std::size_t(layout.valueCount - 3 + k)] = v.color[k];
        deep::Hit hit;
        hit.mask = mask;
        hit.zFront = v.tFront;
        hit.zBack = v.tBack;
        hit.alpha = v.alpha;
        hit.values = w.volumeValues.data();
        hit.flags = deep::kFlagsNone;
        hit.id = scene.media[v.medium].id;
        w.acc->addHit(x, y, hit);
    }
}

void tileSamples(const SamplePattern& pattern, const deep::Box2i& tile,
                 std::vector<CameraSample>& out) {
    out.clear();
    for (int y = tile.min.y; y <= tile.max.y; ++y)
        for (int x = tile.min.x; x <= tile.max.x; ++x)
            for (int r = 0; r < pattern.raysPerPixel(); ++r) out.push_back(pattern.sample(x, y, r));
}

template <class Fn>
void forEachTile(const TileGrid& grid, const RenderOptions& options, Fn&& fn) {
    std::atomic<std::size_t> done{0};
    const std::size_t total = grid.count();
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, total, 1),
            [&](const tbb::blocked_range<std::size_t>& r) {
                for (std::size_t i = r.begin(); i != r.end(); ++i) {
                    const int tx = int(i % std::size_t(grid.countX)),
                              ty = int(i / std::size_t(grid.countX));
                    fn(i, tx, ty, grid.tile(tx, ty));
                    const std::size_t d = ++done;
                    if (options.progress) options.progress(d, total);
                }
            },
            tbb::simple_partitioner());
    });
}

void addStats(RenderStats& into, const RenderStats& s) {
    into.rays += s.rays, into.hits += s.hits, into.truncatedRays += s.truncatedRays;
    into.sampleTests += s.sampleTests, into.dicedMicropolygons += s.dicedMicropolygons;
}

void addCollapse(deep::CollapseStats& into, const deep::CollapseStats& s) {
    into.inputSamples += s.inputSamples, into.outputSamples += s.outputSamples,
        into.copiedSamples += s.copiedSamples;
    into.layeringRepairs += s.layeringRepairs, into.limitMerges += s.limitMerges,
        into.pixelsOverLimit += s.pixelsOverLimit;
    into.maxMergeCost = std::max(into.maxMergeCost, s.maxMergeCost);
}

// Ray mode: every hit along each camera ray of the tile. A pixel's rays are all traced (into
// w.pixelHits) before `onPixel(x, y, samples)`, then `onHit` sees each ray with its hits in
// w.hits.
template <class PixelFn, class HitFn>
void traceTile(const Scene& scene, const CameraModel& cam, const RayTracer& tracer,
               const RenderOptions& options, const deep::Box2i& tile, int rays, Worker& w,
               PixelFn&& onPixel, HitFn&& onHit) {
    const float nearDepth = float(scene.camera.nearDepth), farDepth = float(scene.camera.farDepth);
    w.pixelHits.resize(std::size_t(rays));
    std::size_t k = 0;
    for (int y = tile.min.y; y <= tile.max.y; ++y)
        for (int x = tile.min.x; x <= tile.max.x; ++x, k += std::size_t(rays)) {
            for (int r = 0; r < rays; ++r) {
                const CameraSample& s = w.samples[k + std::size_t(r)];
                const Ray ray = cam.ray(s.x, s.y, s.lensX, s.lensY);
                std::vector<SurfaceHit>& hits = w.pixelHits[std::size_t(r)];
                const std::size_t found =
                    tracer.allHits(ray.origin, ray.direction, nearDepth, farDepth, s.time,
                                   options.maxHitsPerRay, hits);
                ++w.stats.rays;
                w.stats.hits += hits.size();
                if (found > hits.size()) ++w.stats.truncatedRays;
            }
            onPixel(x, y, &w.samples[k]);
            for (int r = 0; r < rays; ++r) {
                const CameraSample& s = w.samples[k + std::size_t(r)];
                std::swap(w.hits, w.pixelHits[std::size_t(r)]);
                onHit(x, y, r, s, cam.ray(s.x, s.y, s.lensX, s.lensY));
                std::swap(w.hits, w.pixelHits[std::size_t(r)]);
            }
        }
}

} // namespace

deep::DeepImage renderDeep(const Scene& scene, const RenderOptions& options,
                           RenderStats* statsOut) {
    const auto start = Clock::now();
    const deep::Box2i window = renderWindow(scene, options);
    if (options.tileSize < 1) throw deep::Error("tile size must be at least 1");
    if (!(options.shadingRate > 0.0f)) throw deep::Error("shading rate must be positive");
    const std::vector<ObjectGeometry> geometry = buildWorldGeometry(scene);
    const CameraModel cam(scene.camera);
    const SamplePattern pattern(options.samplesPerPixel, options.seed, scene.camera.shutterOpen,
                                scene.camera.shutterClose);
    const OutputLayout layout = makeOutputLayout(options.aovs, options.halfColor);
    const TileGrid grid(window, options.tileSize);

    std::optional<RayTracer> tracer;
    std::optional<MicropolygonRenderer> mp;
    ShadingOptions shading = options.shading;
    if (shading.aoSamples <= 0)
        shading.aoSamples =
            options.mode == VisibilityMode::Ray ? std::max(1, 64 / options.samplesPerPixel) : 32;
    if (options.mode == VisibilityMode::Ray || shadingNeedsTracer(scene, shading) ||
        !scene.media.empty())
        tracer.emplace(geometry);
    std::optional<ShadowMaps> maps;
    if (shading.shadows == ShadowMethod::Map && !scene.lights.empty()) {
        if (!tracer) tracer.emplace(geometry);
        maps.emplace(scene, geometry, *tracer, shading.shadowMapResolution, shading.shadowBias,
                     options.threads);
    }
    const Shader shader(scene, options.aovs, tracer ? &*tracer : nullptr, shading,
                        maps ? &*maps : nullptr);
    const bool hbaoOn = scene.ambientOcclusion.enabled && shading.ao == AoMethod::Hbao;
    if (hbaoOn && !tracer) tracer.emplace(geometry);
    if (options.mode == VisibilityMode::Micropolygon)
        mp.emplace(scene, geometry, cam, options.shadingRate, window, options.tileSize);
    // HBAO: the subpixel buffers of the window padded by the largest screen radius, so that a crop
    // sees the same neighbourhood as the whole frame.
    SubpixelBuffer aoBuffer;
    std::vector<float> hbao;
    double aoSeconds = 0;
    if (hbaoOn) {
        const auto aoStart = Clock::now();
        const int pad = int(std::ceil(options.hbao.maxRadiusPixels)) + 1;
        const deep::Box2i padded(
            Imath::V2i(std::max(0, window.min.x - pad), std::max(0, window.min.y - pad)),
            Imath::V2i(std::min(scene.camera.width - 1, window.max.x + pad),
                       std::min(scene.camera.height - 1, window.max.y + pad)));
        const SamplePattern pattern64(64, options.seed, scene.camera.shutterOpen,
                                      scene.camera.shutterClose);
        aoBuffer = buildSubpixelBuffer(*tracer, cam, pattern64, padded, options.hbao.halfResolution,
                                       options.threads);
        HbaoOptions ho = options.hbao;
        ho.radius = float(scene.ambientOcclusion.radius);
        ho.seed = options.seed;
        ho.threads = options.threads;
        hbao = computeHbao(aoBuffer, cam, ho);
        aoSeconds = secondsSince(aoStart);
    }
    std::optional<VolumeIntegrator> volumes;
    if (!scene.media.empty()) {
        VolumeOptions vo = options.volume;
        // Micropolygon hits are shaded before the ray is known: no folding into what lies behind.
        if (options.mode == VisibilityMode::Micropolygon) vo.foldChromatic = false;
        volumes.emplace(scene, shader.lights(), *tracer, vo);
    }
    const VolumeIntegrator* vol = volumes ? &*volumes : nullptr;
    // Media on one depth grid a pixel, so that the collapse can merge them across rays; only
    // when the collapse merges within a depth tolerance (never for the exact collapse).
    std::optional<VolumeGridOptions> gridOptions;
    if (vol && options.volumeGrid && options.collapse.depthTolerance &&
        *options.collapse.depthTolerance > 0) {
        gridOptions.emplace();
        if (options.collapse.depthRelative)
            gridOptions->tolerance = *options.collapse.depthTolerance;
    }
    const VolumeGridOptions* depthGrid = gridOptions ? &*gridOptions : nullptr;
    const SubpixelBuffer* aoBufferPtr = hbaoOn ? &aoBuffer : nullptr;
    const std::vector<float>* hbaoPtr = hbaoOn ? &hbao : nullptr;
    RenderStats stats;
    stats.setupSeconds = secondsSince(start);
    const auto renderStart = Clock::now();

    std::vector<deep::CollapsedTile> collapsed(grid.count());
    tbb::enumerable_thread_specific<Worker> workers;
    const int rays = pattern.raysPerPixel();
    forEachTile(grid, options, [&](std::size_t index, int tx, int ty, const deep::Box2i& tile) {
        Worker& w = workers.local();
        if (!w.acc)
            w.acc.emplace(tile, layout.valueCount, options.collapse);
        else
            w.acc->reset(tile);
        w.values.resize(std::size_t(layout.valueCount));
        tileSamples(pattern, tile, w.samples);
        if (options.mode == VisibilityMode::Ray) {
            traceTile(
                scene, cam, *tracer, options, tile, rays, w,
                [&](int, int, const CameraSample* samples) {
                    pixelVolumes(vol, depthGrid, scene, cam, samples, rays, w);
                },
                [&](int x, int y, int r, const CameraSample& s, const Ray& ray) {
                    const glm::vec3 toCamera = -glm::normalize(ray.direction);
                    w.segments.clear();
                    if (vol) std::swap(w.segments, w.pixelSegments[std::size_t(r)]);
                    std::size_t next = 0;
                    glm::vec3 behind(1.0f);
                    for (std::size_t k = 0; k < w.hits.size(); ++k) {
                        const SurfaceHit& h = w.hits[k];
                        while (next < w.segments.size() && w.segments[next].tBack <= h.t)
                            behind = w.segments[next++].behind;
                        const Object& o = scene.objects[std::size_t(h.object)];
                        ShadingPoint sp{ray.origin + ray.direction * h.t, h.normal, toCamera,
                                        h.object};
                        sp.time = s.time;
                        sp.seed = hash4(std::uint32_t(x), std::uint32_t(y), std::uint32_t(r),
                                        std::uint32_t(k) ^ options.seed);
                        if (hbaoPtr) sp.ao = aoUnderMask(aoBuffer, hbao, x, y, s.mask);
                        deep::Hit hit;
                        hit.mask = s.mask;
                        hit.zFront = hit.zBack = h.t;
                        hit.alpha = shader.shade(sp, w.values.data());
                        if (behind != glm::vec3(1.0f)) // chromatic media in front: the
                                                       // extinction one alpha cannot carry
                            for (int c = 0; c < 3; ++c) w.values[std::size_t(c)] *= behind[c];
                        hit.values = w.values.data();
                        hit.flags =
                            deep::kFlagHardSurface | (o.matte ? deep::kFlagMatte : deep::Flags(0));
                        hit.id = o.id;
                        hit.normal = std::array<float, 3>{h.normal.x, h.normal.y, h.normal.z};
                        w.acc->addHit(x, y, hit);
                    }
                    addVolumeHits(scene, layout, options.aovs.volume, x, y, s.mask, w);
                    if (vol) std::swap(w.segments, w.pixelSegments[std::size_t(r)]);
                });
        } else {
            w.scratch.hitValues.resize(std::size_t(layout.valueCount));
            mp->renderTile(tx, ty, tile, w.samples, rays, shader, w.scratch, *w.acc, w.mp,
                           aoBufferPtr, hbaoPtr);
            if (vol) { // media: the camera rays' surface crossings cut the segments
                std::size_t k = 0;
                w.pixelHits.resize(std::size_t(rays));
                for (int y = tile.min.y; y <= tile.max.y; ++y)
                    for (int x = tile.min.x; x <= tile.max.x; ++x, k += std::size_t(rays)) {
                        for (int r = 0; r < rays; ++r) {
                            const CameraSample& s = w.samples[k + std::size_t(r)];
                            const Ray ray = cam.ray(s.x, s.y, s.lensX, s.lensY);
                            tracer->allHits(ray.origin, ray.direction,
                                            float(scene.camera.nearDepth),
                                            float(scene.camera.farDepth), s.time,
                                            options.maxHitsPerRay, w.pixelHits[std::size_t(r)]);
                        }
                        pixelVolumes(vol, depthGrid, scene, cam, &w.samples[k], rays, w);
                        for (int r = 0; r < rays; ++r) {
                            const CameraSample& s = w.samples[k + std::size_t(r)];
                            std::swap(w.hits, w.pixelHits[std::size_t(r)]);
                            std::swap(w.segments, w.pixelSegments[std::size_t(r)]);
                            addVolumeHits(scene, layout, options.aovs.volume, x, y, s.mask, w);
                            std::swap(w.segments, w.pixelSegments[std::size_t(r)]);
                            std::swap(w.hits, w.pixelHits[std::size_t(r)]);
                        }
                    }
            }
        }
        w.acc->collapse(collapsed[index]);
    });

    std::vector<const deep::CollapsedTile*> pointers;
    for (const auto& t : collapsed) pointers.push_back(&t);
    deep::DeepImage image = deep::assembleDeepImage(window, layout.channels, layout.sampleLayout,
                                                    pointers, options.threads);
    image.setDisplayWindow(
        deep::Box2i(Imath::V2i(0, 0), Imath::V2i(scene.camera.width - 1, scene.camera.height - 1)));
    image.setHasZBack(true);
    // merge()'s canonical sample order (ties in depth broken by flags, mask and values), so that
    // merging the tiles of a cropped farm render gives the whole frame's bits.
    deep::MergeOptions mo;
    mo.threads = options.threads;
    image = deep::merge({&image}, mo);
    stats.renderSeconds = secondsSince(renderStart);
    for (const Worker& w : workers) {
        addStats(stats, w.stats);
        if (w.acc) addCollapse(stats.collapse, w.acc->stats());
        stats.hits += w.mp.hits, stats.sampleTests += w.mp.sampleTests,
            stats.dicedMicropolygons += w.mp.diced;
    }
    if (mp) stats.patches = mp->patchCount(), stats.micropolygons = mp->micropolygonCount();
    stats.aoSeconds = aoSeconds;
    stats.samples = image.sampleCount();
    if (statsOut) *statsOut = stats;
    return image;
}

deep::FlatImage renderFlat(const Scene& scene, const RenderOptions& options,
                           RenderStats* statsOut) {
    const auto start = Clock::now();
    const deep::Box2i window = renderWindow(scene, options);
    const std::vector<ObjectGeometry> geometry = buildWorldGeometry(scene);
    const CameraModel cam(scene.camera);
    const SamplePattern pattern(options.samplesPerPixel, options.seed, scene.camera.shutterOpen,
                                scene.camera.shutterClose);
    const RayTracer tracer(geometry);
    ShadingOptions shading = options.shading;
    if (shading.aoSamples <= 0) shading.aoSamples = std::max(1, 64 / options.samplesPerPixel);
    const Shader shader(scene, AovSet{}, &tracer, shading);
    std::optional<VolumeIntegrator> volumes;
    if (!scene.media.empty()) volumes.emplace(scene, shader.lights(), tracer, options.volume);
    const VolumeIntegrator* vol = volumes ? &*volumes : nullptr;
    const TileGrid grid(window, options.tileSize);
    RenderStats stats;
    stats.setupSeconds = secondsSince(start);
    const auto renderStart = Clock::now();

    deep::FlatImage flat(
        window,
        deep::Box2i(Imath::V2i(0, 0), Imath::V2i(scene.camera.width - 1, scene.camera.height - 1)),
        {"R", "G", "B", "A"});
    tbb::enumerable_thread_specific<Worker> workers;
    const int rays = pattern.raysPerPixel();
    forEachTile(grid, options, [&](std::size_t, int, int, const deep::Box2i& tile) {
        Worker& w = workers.local();
        w.values.resize(3);
        tileSamples(pattern, tile, w.samples);
        double sum[4] = {0, 0, 0, 0};
        traceTile(
            scene, cam, tracer, options, tile, rays, w, [](int, int, const CameraSample*) {},
            [&](int x, int y, int r, const CameraSample& cs, const Ray& ray) {
                if (r == 0) sum[0] = sum[1] = sum[2] = sum[3] = 0;
                const glm::vec3 toCamera = -glm::normalize(ray.direction);
                volumeSegments(vol, scene, ray, cs.time, w);
                double transmit = 1, c[4] = {0, 0, 0, 0};
                std::size_t next = 0;
                glm::vec3 behind(1.0f);
                auto addSegmentsBefore = [&](float t) { // media segments ending by t, front to back
                    while (next < w.segments.size() && w.segments[next].tBack <= t) {
                        const VolumeSegment& v = w.segments[next++];
                        for (int k = 0; k < 3; ++k) c[k] += transmit * v.color[k];
                        c[3] += transmit * v.alpha;
                        transmit *= 1.0 - v.alpha;
                        behind = v.behind;
                    }
                };
                for (std::size_t k = 0; k < w.hits.size(); ++k) { // sorted near to far: "over"
                    const SurfaceHit& h = w.hits[k];
                    addSegmentsBefore(h.t);
                    ShadingPoint sp{ray.origin + ray.direction * h.t, h.normal, toCamera, h.object};
                    sp.time = cs.time;
                    sp.seed = hash4(std::uint32_t(x), std::uint32_t(y), std::uint32_t(r),
                                    std::uint32_t(k) ^ options.seed);
                    const double a = shader.shade(sp, w.values.data());
                    if (!scene.objects[std::size_t(h.object)].matte) {
                        for (int q = 0; q < 3; ++q)
                            c[q] += transmit * w.values[std::size_t(q)] * behind[q];
                        c[3] += transmit * a;
                    }
                    transmit *= 1.0 - a;
                }
                addSegmentsBefore(HUGE_VALF);
                for (int k = 0; k < 4; ++k) sum[k] += c[k];
                if (r == rays - 1)
                    for (int k = 0; k < 4; ++k) flat.at(k, x, y) = float(sum[k] / rays);
            });
    });
    stats.renderSeconds = secondsSince(renderStart);
    for (const Worker& w : workers) addStats(stats, w.stats);
    if (statsOut) *statsOut = stats;
    return flat;
}

} // namespace render
