// Collapsing hits as a renderer produces them, tile by tile (collapse.h states the rules).
//
// Use:
//   deep::TileAccumulator acc(tile, 3, options);          // one per render thread
//   for each ray through subpixel k of pixel (x, y), for each surface or volume segment it meets:
//       deep::Hit h;  h.mask = deep::Mask(1) << k;  h.zFront = h.zBack = t;  h.alpha = a;
//       h.values = rgb;  h.id = objectId;  acc.addHit(x, y, h);
//   deep::CollapsedTile& done = tiles[i];  acc.collapse(done);  acc.reset(nextTile);
//   ...when every tile is done:
//   deep::DeepImage image = deep::assembleDeepImage(window, channels, layout, tilePointers);
//
// Threads: a TileAccumulator and a CollapsedTile are used by one thread at a time; distinct
// objects share nothing (no global state, no lock), so one accumulator per render thread, each
// working on its own tiles, scales freely. assembleDeepImage copies tiles in parallel.
//
// Memory: hits are appended to flat buffers that keep their capacity across collapse() and
// reset(), and the collapsing engine keeps its scratch between pixels, so an accumulator that
// is reused for tile after tile allocates nothing once it has seen its largest tile.
//
// Order: the result depends only on the set of hits of each pixel, never on the order of the
// addHit calls (hits are sorted by a total order first).
//
// Several hits of one pixel in one subpixel are layers along that subpixel's ray and composite
// front to back. A renderer that shoots several rays per subpixel must average their hits
// itself (or give each ray's hits a weight by scaling alpha and values) before adding them.
#pragma once

#include <deep/collapse.h>
#include <deep/deep_image.h>
#include <deep/run_options.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace deep {

/// One hit: a surface crossing or a volume segment seen through some subpixels of a pixel.
struct Hit {
    Mask mask = 0;                   ///< subpixels: Mask(1) << k for one ray through subpixel k
                                     ///< (k = subpixelIndex(sx, sy)); 0 = the whole pixel
    float zFront = 0.0f;             ///< depth along the view axis
    float zBack = 0.0f;              ///< == zFront for a surface hit
    float alpha = 0.0f;              ///< in [0, 1]
    const float* values = nullptr;   ///< channelCount premultiplied values, read during addHit
    Flags flags = kFlagHardSurface;  ///< 0 for a volume segment (log); add kFlagMatte for holdouts
    std::optional<std::uint32_t> id; ///< geometry / object id (the id key)
    std::optional<std::array<float, 3>> normal; ///< any length (the normal key)
};

/// Where collapsed samples go in a DeepImage.
struct SampleLayout {
    std::vector<int> valueChannels; ///< image channel of each hit value (channelCount entries)
    int alphaChannel = -1;          ///< image channel for alpha, -1 = not written
    int idChannel = -1;             ///< UINT (or float) channel for the id, -1 = not written
};

/// The collapsed samples of one tile, sorted by (Z, ZBack) in each pixel.
class CollapsedTile {
public:
    const Box2i& tile() const { return tile_; }
    int channelCount() const { return channelCount_; }
    std::size_t sampleCount() const { return zf_.size(); }
    std::uint32_t sampleCount(int x, int y) const;
    /// Samples of pixel (x, y) (inside tile()) as indices into the arrays below.
    SampleRange samples(int x, int y) const;

    const float* zFront() const { return zf_.data(); }
    const float* zBack() const { return zb_.data(); }
    const Mask* masks() const { return masks_.data(); }
    const Flags* flags() const { return flags_.data(); }
    const float* alpha() const { return alpha_.data(); }
    const float* values() const { return values_.data(); } ///< channelCount per sample
    /// The id of each sample (of its cluster's first hit); hasId() false where it had none.
    const std::uint32_t* ids() const { return ids_.data(); }
    bool hasId(std::size_t sample) const { return hasId_[sample] != 0; }

    /// Writes this tile's per-pixel counts into `counts`, indexed like the pixels of an image over
    /// `dataWindow` (row by row). Pixels outside the data window are ignored.
    void writeCounts(const Box2i& dataWindow, std::uint32_t* counts) const;
    /// Copies the samples into `image`, whose counts must be the ones writeCounts gave (Error
    /// otherwise). HALF channels receive half-rounded values.
    void writeSamples(DeepImage& image, const SampleLayout& layout) const;

private:
    friend class TileAccumulator;
    Box2i tile_;
    int channelCount_ = 0;
    std::vector<std::uint64_t> offsets_; ///< per tile pixel + 1
    std::vector<float> zf_, zb_, alpha_, values_;
    std::vector<Mask> masks_;
    std::vector<Flags> flags_;
    std::vector<std::uint32_t> ids_;
    std::vector<std::uint8_t> hasId_;
};

/// How hits reach a TileAccumulator.
enum class HitOrder {
    Any,         ///< any order: buffered, bucketed by pixel at collapse()
    PixelByPixel ///< every hit of a pixel before any hit of a pixel later in the tile's row
                 ///< order: each pixel is collapsed as soon as the next one starts, from one
                 ///< buffer (no bucketing, no second copy); same result as Any
};

/// Gathers the hits of one tile and collapses them.
class TileAccumulator {
public:
    TileAccumulator(const Box2i& tile, int channelCount, const CollapseOptions& options = {});
    ~TileAccumulator();
    TileAccumulator(TileAccumulator&&) noexcept;
    TileAccumulator& operator=(TileAccumulator&&) noexcept;

    const Box2i& tile() const { return tile_; }
    /// Starts a new tile, dropping any hits not collapsed (buffers are kept); hits in `order`.
    void reset(const Box2i& tile, HitOrder order = HitOrder::Any);
    /// Adds a hit of pixel (x, y), which must lie in the tile (Error otherwise). With
    /// HitOrder::PixelByPixel a hit of a pixel before the current one is an Error, and a
    /// pixel's collapse errors (work limits) are thrown here, when the next pixel starts.
    void addHit(int x, int y, const Hit& hit);
    std::size_t hitCount() const;
    /// Collapses every pixel of the tile into `out` (its buffers are reused) and empties the
    /// accumulator. Adds to stats().
    void collapse(CollapsedTile& out);
    /// Totals over every collapse() since construction.
    const CollapseStats& stats() const;

private:
    struct Impl;
    Box2i tile_;
    std::unique_ptr<Impl> impl_;
};

/// An image over `dataWindow` holding the samples of `tiles` (which must not overlap; pixels no
/// tile covers stay empty). Has masks, ZBack and DeepState::Sorted.
DeepImage assembleDeepImage(const Box2i& dataWindow, std::vector<Channel> channels,
                            const SampleLayout& layout,
                            const std::vector<const CollapsedTile*>& tiles,
                            const RunOptions& options = {});

} // namespace deep
