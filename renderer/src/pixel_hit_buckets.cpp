#include "pixel_hit_buckets.h"

#include <stdexcept>
#include <string>

namespace render {

void PixelHitBuckets::start(const deep::Box2i& tile, int valueCount) {
    tile_ = tile;
    width_ = tile.max.x - tile.min.x + 1;
    valueCount_ = valueCount;
    hits_.clear();
    values_.clear();
}

void PixelHitBuckets::add(int x, int y, const deep::Hit& h) {
    if (!tile_.intersects(Imath::V2i(x, y)))
        throw std::logic_error("PixelHitBuckets: hit at (" + std::to_string(x) + "," +
                               std::to_string(y) + ") outside the tile");
    Stored& s = hits_.emplace_back(); // fields in place
    s.pixel =
        std::uint32_t(y - tile_.min.y) * std::uint32_t(width_) + std::uint32_t(x - tile_.min.x);
    s.flags = h.flags;
    s.hasId = h.id.has_value();
    s.id = h.id.value_or(0);
    s.hasNormal = h.normal.has_value();
    for (int c = 0; c < 3; ++c) s.normal[c] = h.normal ? (*h.normal)[c] : 0.0f;
    s.mask = h.mask;
    s.zFront = h.zFront;
    s.zBack = h.zBack;
    s.alpha = h.alpha;
    // One by one: a range insert is a call a hit for a few floats.
    for (int v = 0; v < valueCount_; ++v) values_.push_back(h.values[v]);
}

void PixelHitBuckets::order() {
    const std::size_t pixels = std::size_t(width_) * std::size_t(tile_.max.y - tile_.min.y + 1);
    start_.assign(pixels + 1, 0);
    for (const Stored& s : hits_) ++start_[s.pixel + 1];
    for (std::size_t p = 0; p < pixels; ++p) start_[p + 1] += start_[p];
    order_.resize(hits_.size());
    for (std::uint32_t i = 0; i < hits_.size(); ++i) order_[start_[hits_[i].pixel]++] = i;
}

} // namespace render
