// What a render builds once before its tiles: the render window cut into tiles, the world
// geometry, camera and sample pattern, the ray tracer, shadow maps, shader, HBAO, media with
// their depth grid, the micropolygon split and the deep output's layout. The tile renderers
// (ray_tiles.h, reyes_tiles.h, flat_tiles.h) read it from every thread; nothing in it changes
// after construction.
#pragma once

#include "camera_model.h"
#include "hbao.h"
#include "micropolygons.h"
#include "ray_tracer.h"
#include "render.h"
#include "sample_pattern.h"
#include "shading.h"
#include "shadow_map.h"
#include "volume.h"
#include "volume_grid.h"
#include "world_geometry.h"

#include <cstddef>
#include <optional>
#include <vector>

namespace render {

/// One tile of the render window: its index in the grid (row by row), grid column and row, pixels.
struct Tile {
    std::size_t index = 0;
    int column = 0, row = 0;
    deep::Box2i pixels;
};

/// The render window cut into squares of `size` pixels from its minimum corner (the last row and
/// column clipped to the window).
struct TileGrid {
    deep::Box2i window;
    int size, countX, countY;
    TileGrid(const deep::Box2i& w, int s)
        : window(w), size(s), countX((w.max.x - w.min.x + s) / s),
          countY((w.max.y - w.min.y + s) / s) {}
    std::size_t count() const { return std::size_t(countX) * std::size_t(countY); }
    Tile tile(std::size_t index) const;
};

/// What the frame is for: renderDeep, or renderFlat's reference (ray visibility, no AOVs, no
/// shadow maps, HBAO or depth grid).
enum class FrameUse { Deep, FlatReference };

/// Screen-space AO of the window: the subpixel buffer and its HBAO (hbao.h).
struct HbaoField {
    SubpixelBuffer buffer;
    std::vector<float> ao;
};

/// `scene` and `options` must outlive the frame, which refers to them.
struct Frame {
    /// Throws deep::Error for a crop outside the frame, a tile size below 1, a shading rate that
    /// is not positive (Deep), and whatever loading the scene's files or building the media
    /// throws.
    Frame(const Scene& scene, const RenderOptions& options, FrameUse use);
    Frame(const Frame&) = delete;
    Frame& operator=(const Frame&) = delete;

    const Scene& scene;
    const RenderOptions& options;
    VisibilityMode mode; ///< Ray for the flat reference
    deep::Box2i window;  ///< the pixels rendered (renderWindow)
    TileGrid grid;       ///< of the window, options.tileSize pixels a side
    std::vector<ObjectGeometry> geometry;
    CameraModel camera;
    SamplePattern pattern;
    AovSet aovs;         ///< what the shader writes beyond R, G, B: options.aovs, or none (flat)
    OutputLayout layout; ///< the values of a hit (layout.valueCount) and the deep channels
    /// Camera rays (ray mode, media), shadow and AO rays, shadow maps, HBAO's subpixel buffer.
    std::optional<RayTracer> tracer;
    std::optional<ShadowMaps> shadowMaps;              ///< with --shadows map and lights (Deep)
    std::optional<Shader> shader;                      ///< always made
    std::optional<MicropolygonRenderer> micropolygons; ///< the split, in reyes mode
    std::optional<HbaoField> hbao;                     ///< when the scene's AO is HBAO (Deep)
    double aoSeconds = 0;                              ///< wall clock of the HBAO pre-pass
    std::optional<VolumeIntegrator> volumes;           ///< when the scene has media of density > 0
    /// Media on one depth grid a pixel (volume_grid.h): Deep, with options.volumeGrid and a
    /// collapse depth tolerance > 0.
    std::optional<VolumeGridOptions> volumeGrid;
};

} // namespace render
