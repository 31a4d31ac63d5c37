// The one place where the renderer's hits become deep samples, for both visibility modes: surface
// hits and media segments go into a tile's deep::TileAccumulator with their flags, ids, normals
// and channel values (R, G, B, then the AOVs of the output layout).
#pragma once

#include "hit_preclusters.h"
#include "pixel_hit_buckets.h"
#include "render.h"
#include "scene.h"
#include "shading.h"
#include "volume.h"

#include <deep/sample_accumulator.h>

#include <glm/glm.hpp>

#include <optional>
#include <vector>

namespace render {

/// Where a camera sample's deep samples go: its pixel and its subpixels.
struct SampleSite {
    int x = 0, y = 0;
    deep::Mask mask = 0;
};

/// A shaded surface crossing: a point sample.
struct SurfaceSample {
    float depth = 0;
    float alpha = 0;
    const float* values = nullptr; ///< the layout's valueCount values, premultiplied
    glm::vec3 normal{0};           ///< world normal (the collapse's normal key)
};

/// Per-thread: the accumulator, reset tile after tile, and the scratch of the media samples.
class TileSamples {
public:
    /// Starts `tile` of a render of `scene` in `layout` with `options` (collapse, volume AOV);
    /// the arguments must outlive the tile. `order`: how the caller adds the tile's hits
    /// (deep::HitOrder::PixelByPixel collapses each pixel as soon as the next one starts, and
    /// folds its point surface hits into pre-clusters first: hit_preclusters.h). With
    /// deep::HitOrder::Any, where the pre-clusters apply, the tile's hits are kept by pixel
    /// (pixel_hit_buckets.h) and handed on pixel by pixel at collapse(), through the same
    /// pre-clusters; otherwise they go straight to the accumulator. The result is the same.
    void start(const Scene& scene, const OutputLayout& layout, const RenderOptions& options,
               const deep::Box2i& tile, deep::HitOrder order = deep::HitOrder::Any);
    /// A hit of scene object `object`: hard-surface flag, the matte flag for a matte object, the
    /// object's id, `s`'s normal and values.
    void addSurface(const SampleSite& at, int object, const SurfaceSample& s);
    /// Media segments: flags 0 (log interpolation) over [tFront, tBack], the medium's id, the
    /// segment's color in R, G, B and, with the volume AOV, in volume.R/G/B; the other values 0.
    void addVolume(const SampleSite& at, const std::vector<VolumeSegment>& segments);
    /// Collapses the tile into `out`.
    void collapse(deep::CollapsedTile& out);
    /// The accumulator's collapse statistics, counting every hit added (folded or not) as an
    /// input sample; zero before the first tile.
    deep::CollapseStats stats() const;
    /// Hits folded into pre-clusters (never given to the accumulator) since the first tile.
    std::uint64_t foldedHits() const { return saved_ + pre_.saved(); }

private:
    void add(const SampleSite& at, const deep::Hit& hit);
    void addInOrder(int x, int y, const deep::Hit& hit); // pixel by pixel where pre_ is on
    void endPixel();

    const Scene* scene_ = nullptr;
    int valueCount_ = 0;
    bool volumeAov_ = false;
    std::optional<deep::TileAccumulator> acc_;
    std::vector<float> volumeValues_;
    HitPreclusters pre_;
    bool bucketed_ = false; // hits kept in buckets_ until collapse()
    PixelHitBuckets buckets_;
    bool pixelOpen_ = false; // pre_ holds hits of pixel (px_, py_)
    int px_ = 0, py_ = 0;
    std::uint64_t saved_ = 0; // hits folded away in the tiles before
};

} // namespace render
