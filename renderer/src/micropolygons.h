// Micropolygon ("reyes") visibility: bound, split and dice every surface into grids of
// micropolygons about `shadingRate` pixels in area, shade at grid vertices, and sample the
// micropolygons at the camera samples of the ray mode (same positions, times, lens points).
//
// Splitting happens once per frame (the patch list with raster bounds, including motion and
// the circle of confusion); each tile then dices the patches that touch it. A patch that spans
// several tiles is diced identically in each, so tiles meet without cracks and a cropped render
// equals the matching part of the full frame. Motion blur moves the grid vertices linearly
// between the objects' two transforms; depth of field projects them through the sample's lens
// point. Surfaces crossing the near plane are clipped at micropolygon granularity.
#pragma once

#include "camera_model.h"
#include "hbao.h"
#include "sample_pattern.h"
#include "shading.h"
#include "tile_samples.h"
#include "world_geometry.h"

#include <cstdint>
#include <vector>

namespace render {

struct MicropolygonStats {
    std::uint64_t patches = 0;       ///< diceable patches in the frame
    std::uint64_t micropolygons = 0; ///< in the frame (each counted once)
    std::uint64_t diced = 0;         ///< diced, counting patches re-diced by several tiles
    std::uint64_t sampleTests = 0;   ///< point-in-micropolygon tests
    std::uint64_t hits = 0;
};

/// One tile of the window's grid (tiles of `tileSize` pixels from window.min, row by row): its
/// column and row, its pixels, and their camera samples (row by row, raysPerPixel a pixel).
struct MicropolygonTile {
    int column = 0, row = 0;
    deep::Box2i pixels;
    const CameraSample* samples = nullptr;
    int raysPerPixel = 1;
};

/// How grid vertices are shaded: the shader, HBAO read at the vertex's raster position
/// (aoBuffer and hbao both set, or both null for none), and the specular filter (shading.h).
struct VertexShading {
    const Shader* shader = nullptr;
    const SubpixelBuffer* aoBuffer = nullptr;
    const std::vector<float>* hbao = nullptr;
    float specularWidening = 0;
    SpecularFilter specularFilter = SpecularFilter::Widen;
};

class MicropolygonRenderer {
public:
    /// Splits every object of `geometry` against `window` (the pixels to render), bucketing the
    /// resulting patches into tiles of `tileSize` pixels starting at window.min.
    MicropolygonRenderer(const std::vector<ObjectGeometry>& geometry, const CameraModel& camera,
                         float shadingRate, const deep::Box2i& window, int tileSize);

    struct Scratch; ///< per-thread buffers and counters

    /// Renders one tile of the window's grid: hits go to `out` (started on the tile), counts to
    /// scratch.stats.
    void renderTile(const MicropolygonTile& tile, const VertexShading& shading, Scratch& scratch,
                    TileSamples& out) const;

    std::uint64_t patchCount() const { return patches_.size(); }
    std::uint64_t micropolygonCount() const { return micropolygons_; }

    struct Patch {
        std::uint32_t geometry, primitive;
        float u0, u1, v0, v1;
        std::uint16_t nu, nv;
        float x0, y0, x1, y1; ///< raster bound (all times, circle of confusion included)
    };

private:
    class TileRun;

    void split(std::uint32_t geometry, std::uint32_t primitive, float u0, float u1, float v0,
               float v1);

    const std::vector<ObjectGeometry>& geometry_;
    const CameraModel& camera_;
    float shadingRate_;
    deep::Box2i window_;
    int tileSize_, tilesX_ = 0, tilesY_ = 0;
    std::vector<Patch> patches_;
    std::vector<std::vector<std::uint32_t>> tilePatches_;
    std::uint64_t micropolygons_ = 0;
};

struct MicropolygonRenderer::Scratch {
    std::vector<glm::vec3> p0, p1, n;      // world positions at open/close, normals
    std::vector<glm::vec3> r0, r1;         // raster x, y and depth at open/close (pinhole)
    std::vector<glm::vec3> rSlices;        // moving grids: at the inner time-slice cuts, per vertex
    std::vector<std::uint32_t> sliceStart; // per tile pixel and slice: its rays in sliceRays
    std::vector<std::uint16_t> sliceRays;  // the tile's rays, per pixel grouped by time slice
    std::vector<std::uint32_t> lensStart;  // with a lens: per lens cell and tile pixel, its rays
    std::vector<std::uint32_t> lensFill;   // (the counting sort's fill positions)
    // The tile's rays by cell then pixel, as separate x, y, lens x, lens y arrays (a lens
    // check tests four at once), each padded by 4 entries for a last partial group.
    std::vector<float> lensX, lensY, lensLX, lensLY;
    std::vector<std::uint32_t> lensAt;     // each one's index in the tile's samples
    std::vector<float> values, alpha;      // shaded at the vertices
    std::vector<float> visibility;         // PerSample: each light's, per vertex
    std::vector<float> sampleVisibility;   // PerSample: each light's, at one camera sample
    std::vector<float> hitValues;          // one hit's values: the caller sizes it to the layout
    MicropolygonStats stats;               // diced, sample tests, hits (summed over the tiles)
};

} // namespace render
