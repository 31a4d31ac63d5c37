#include "frame.h"

#include <deep/error.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace render {
namespace {

// The render window, after the options every tile depends on are checked.
deep::Box2i checkedWindow(const Scene& scene, const RenderOptions& options, FrameUse use) {
    const deep::Box2i window = renderWindow(scene, options);
    if (options.tileSize < 1) throw deep::Error("tile size must be at least 1");
    if (use == FrameUse::Deep && !(options.shadingRate > 0.0f))
        throw deep::Error("shading rate must be positive");
    return window;
}

// The shading options with the automatic AO ray count resolved: 64 a pixel over the camera
// samples in ray mode, 32 for micropolygons (shaded about once a pixel).
ShadingOptions resolvedShading(const RenderOptions& options, VisibilityMode mode) {
    ShadingOptions shading = options.shading;
    shading.seed = options.seed;
    if (shading.aoSamples <= 0)
        shading.aoSamples =
            mode == VisibilityMode::Ray ? std::max(1, 64 / options.samplesPerPixel) : 32;
    return shading;
}

// HBAO over the window padded by the largest screen radius, so that a crop sees the same
// neighbourhood as the whole frame.
HbaoField computeHbaoField(const Frame& frame) {
    const Scene& scene = frame.scene;
    const RenderOptions& options = frame.options;
    const deep::Box2i& window = frame.window;
    const int pad = int(std::ceil(options.hbao.maxRadiusPixels)) + 1;
    const deep::Box2i padded(
        Imath::V2i(std::max(0, window.min.x - pad), std::max(0, window.min.y - pad)),
        Imath::V2i(std::min(scene.camera.width - 1, window.max.x + pad),
                   std::min(scene.camera.height - 1, window.max.y + pad)));
    const SamplePattern pattern64(64, options.seed, scene.camera.shutterOpen,
                                  scene.camera.shutterClose);
    HbaoField field;
    field.buffer = buildSubpixelBuffer(*frame.tracer, frame.camera, pattern64, padded,
                                       options.hbao.texelsPerPixel, options.threads);
    HbaoOptions ho = options.hbao;
    ho.radius = float(scene.ambientOcclusion.radius);
    ho.seed = options.seed;
    ho.threads = options.threads;
    field.ao = computeHbao(field.buffer, frame.camera, ho);
    return field;
}

} // namespace

Tile TileGrid::tile(std::size_t index) const {
    Tile t;
    t.index = index;
    t.column = int(index % std::size_t(countX));
    t.row = int(index / std::size_t(countX));
    const Imath::V2i lo(window.min.x + t.column * size, window.min.y + t.row * size);
    t.pixels = {lo, Imath::V2i(std::min(window.max.x, lo.x + size - 1),
                               std::min(window.max.y, lo.y + size - 1))};
    return t;
}

Frame::Frame(const Scene& s, const RenderOptions& o, FrameUse use)
    : scene(s), options(o), mode(use == FrameUse::Deep ? o.mode : VisibilityMode::Ray),
      window(checkedWindow(s, o, use)), grid(window, o.tileSize), geometry(buildWorldGeometry(s)),
      camera(s.camera),
      pattern(o.samplesPerPixel, o.seed, s.camera.shutterOpen, s.camera.shutterClose),
      aovs(use == FrameUse::Deep ? o.aovs : AovSet{}), layout(makeOutputLayout(aovs, o.halfColor)) {
    const bool deepUse = use == FrameUse::Deep;
    const ShadingOptions shading = resolvedShading(options, mode);
    if (mode == VisibilityMode::Ray || shadingNeedsTracer(scene, shading) || !scene.media.empty())
        tracer.emplace(geometry);
    if (deepUse && shading.shadows == ShadowMethod::Map && !scene.lights.empty()) {
        if (!tracer) tracer.emplace(geometry);
        shadowMaps.emplace(scene, geometry, *tracer, shading.shadowMapResolution,
                           shading.shadowBias, options.threads);
    }
    shader.emplace(scene, aovs, tracer ? &*tracer : nullptr, shading,
                   shadowMaps ? &*shadowMaps : nullptr);
    // HBAO traces its subpixel buffer; the shader made above keeps the tracer it had.
    const bool hbaoOn = deepUse && scene.ambientOcclusion.enabled && shading.ao == AoMethod::Hbao &&
                        aoSeen(scene, aovs);
    if (hbaoOn && !tracer) tracer.emplace(geometry);
    if (mode == VisibilityMode::Micropolygon)
        micropolygons.emplace(geometry, camera, options.shadingRate, window, options.tileSize);
    if (hbaoOn) {
        const auto aoStart = std::chrono::steady_clock::now();
        hbao.emplace(computeHbaoField(*this));
        aoSeconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - aoStart).count();
    }
    if (!scene.media.empty()) {
        VolumeOptions vo = options.volume;
        // Micropolygon hits are shaded before the ray is known: no folding into what lies behind.
        if (mode == VisibilityMode::Micropolygon) vo.foldChromatic = false;
        volumes.emplace(scene, shader->lights(), *tracer, vo); // checks every medium
        // Media of zero density neither light nor hide anything: no volume work at all.
        bool dense = false;
        for (const Medium& m : scene.media)
            dense = dense || m.scattering + m.absorption != glm::dvec3(0);
        if (!dense) volumes.reset();
    }
    // Media on one depth grid a pixel, so that the collapse can merge them across rays; only
    // when the collapse merges within a depth tolerance (never for the exact collapse).
    if (deepUse && volumes && options.volumeGrid && options.collapse.depthTolerance &&
        *options.collapse.depthTolerance > 0) {
        volumeGrid.emplace();
        if (options.collapse.depthRelative)
            volumeGrid->tolerance = *options.collapse.depthTolerance;
    }
}

} // namespace render
