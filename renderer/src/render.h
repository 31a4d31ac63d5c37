// Rendering a scene to a deep image (either visibility mode) or, for reference, to a flat image
// the conventional way (ray mode, each ray composited, rays averaged with a box filter).
#pragma once

#include "hbao.h"
#include "scene.h"
#include "shading.h"
#include "volume.h"

#include <deep/collapse.h>
#include <deep/deep_image.h>
#include <deep/flat_image.h>

#include <cstdint>
#include <functional>
#include <optional>

namespace render {

enum class VisibilityMode { Ray, Micropolygon };

struct RenderOptions {
    VisibilityMode mode = VisibilityMode::Ray;
    int samplesPerPixel = 64; ///< 64, 16, 4 or 1 camera samples a pixel; masks stay 8x8
    float shadingRate = 1.0f; ///< micropolygon area in pixels
    /// Micropolygons: specular lobes widened by this times the squared normal angle a
    /// micropolygon spans (shading.h SpecularFilter; with PerSample and Footprint the
    /// environment's lobe only); 0 = off. 1/6: the normals taken as uniform over that angle
    /// (variance angle^2 / 12 an axis), alpha^2 grown by twice it.
    float specularWidening = 1.0f / 6;
    /// Micropolygons: how the lights' specular lobe is shaded (shading.h SpecularFilter): at
    /// the camera samples by default, so reyes highlights converge to ray mode's.
    SpecularFilter specularFilter = SpecularFilter::PerSample;
    std::uint32_t seed = 0;
    int tileSize = 32;               ///< pixels a tile side
    std::optional<deep::Box2i> crop; ///< pixels to render (inclusive); absent = the whole frame
    AovSet aovs;
    ShadingOptions shading;
    VolumeOptions volume;            ///< media (scene "media"): method and steps
    HbaoOptions hbao;                ///< when shading.ao == Hbao (radius comes from the scene)
    bool halfColor = false;          ///< R, G, B, A as half (default float)
    std::size_t maxHitsPerRay = 256; ///< the nearest ones are kept
    deep::CollapseOptions collapse = defaultCollapse();
    /// Media: put every ray's volume segments on one depth grid a pixel (volume_grid.h) so that
    /// the collapse merges them across rays. Only with a collapse depth tolerance > 0 (the
    /// default collapse, not the exact one); its relative tolerance chains the grid's depths.
    bool volumeGrid = true;
    int threads = 0; ///< 0 = all cores; the output does not depend on it
    std::function<void(std::size_t tilesDone, std::size_t tiles)>
        progress; ///< called from any thread

    /// Hits of different objects never merge; otherwise the recommended preset (collapse.h).
    static deep::CollapseOptions defaultCollapse();
    /// Hits merge only when identical (flatten of the output == the flat reference render).
    static deep::CollapseOptions exactCollapse();
};

struct RenderStats {
    std::uint64_t rays = 0, hits = 0, truncatedRays = 0;
    std::uint64_t patches = 0, micropolygons = 0, dicedMicropolygons = 0, sampleTests = 0;
    std::uint64_t samples = 0;                  ///< deep samples written
    double setupSeconds = 0, renderSeconds = 0; ///< wall clock: geometry + BVH or split; tiles
    deep::CollapseStats collapse;
    double aoSeconds = 0; ///< HBAO pre-pass (subpixel buffer + HBAO), wall clock
};

/// The window a render covers: the crop (checked against the frame: Error when outside) or the
/// whole frame.
deep::Box2i renderWindow(const Scene& scene, const RenderOptions& options);

/// Renders the deep image: data window = the render window, display window = the frame, samples
/// with subpixel masks, hard-surface flags, matte flags for matte objects, the requested AOVs.
deep::DeepImage renderDeep(const Scene& scene, const RenderOptions& options,
                           RenderStats* stats = nullptr);

/// The reference: ray mode, every camera ray's hits composited front to back ("over", mattes
/// holding out), the rays of a pixel averaged. Channels R, G, B, A.
deep::FlatImage renderFlat(const Scene& scene, const RenderOptions& options,
                           RenderStats* stats = nullptr);

} // namespace render
