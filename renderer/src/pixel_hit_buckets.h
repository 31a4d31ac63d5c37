// Hits that arrive in any pixel order (the micropolygon mode's: a micropolygon's hits fall on
// the pixels under it, grid after grid), kept for one tile and handed on pixel by pixel in the
// tile's row order, each pixel's in arrival order. So a consumer that needs a pixel's hits
// together (the pre-clusters, then the accumulator's deep::HitOrder::PixelByPixel) can take
// them. The hit's values and normal are copied on add(); buffers keep their capacity.
#pragma once

#include <deep/sample_accumulator.h>

#include <cstdint>
#include <vector>

namespace render {

class PixelHitBuckets {
public:
    /// Empties the buckets for the pixels of `tile`, hits of `valueCount` values.
    void start(const deep::Box2i& tile, int valueCount);
    /// A hit of pixel (x, y), inside the tile.
    void add(int x, int y, const deep::Hit& hit);
    std::size_t size() const { return hits_.size(); }
    /// Calls f(x, y, hit) for every hit, pixels in row order, then empties the buckets. The
    /// hit's values point into the buckets and stay valid until the next add() or start().
    template <class F>
    void drain(F&& f);

private:
    void order(); // fills order_: hit indices grouped by pixel, stable

    struct Stored {
        std::uint32_t pixel; // in the tile, row by row
        deep::Flags flags;
        bool hasId, hasNormal;
        std::uint32_t id;
        deep::Mask mask;
        float zFront, zBack, alpha;
        float normal[3];
    };
    deep::Box2i tile_;
    int width_ = 0, valueCount_ = 0;
    std::vector<Stored> hits_;
    std::vector<float> values_; // valueCount_ a hit
    std::vector<std::uint32_t> start_, order_;
};

template <class F>
void PixelHitBuckets::drain(F&& f) {
    order();
    deep::Hit h;
    // A tile's hits (megabytes) are read out of arrival order: fetched a few hits ahead.
    constexpr std::size_t kAhead = 16;
    const std::size_t n = order_.size();
    for (std::size_t k = 0; k < n; ++k) {
        if (k + kAhead < n) {
            const std::uint32_t next = order_[k + kAhead];
            __builtin_prefetch(&hits_[next]);
            __builtin_prefetch(values_.data() + std::size_t(next) * std::size_t(valueCount_));
        }
        const std::uint32_t i = order_[k];
        const Stored& s = hits_[i];
        h.mask = s.mask;
        h.zFront = s.zFront;
        h.zBack = s.zBack;
        h.alpha = s.alpha;
        h.values = values_.data() + std::size_t(i) * std::size_t(valueCount_);
        h.flags = s.flags;
        if (s.hasId)
            h.id = s.id;
        else
            h.id.reset();
        if (s.hasNormal)
            h.normal = std::array<float, 3>{s.normal[0], s.normal[1], s.normal[2]};
        else
            h.normal.reset();
        f(tile_.min.x + int(s.pixel % std::uint32_t(width_)),
          tile_.min.y + int(s.pixel / std::uint32_t(width_)), h);
    }
    hits_.clear();
    values_.clear();
}

} // namespace render
