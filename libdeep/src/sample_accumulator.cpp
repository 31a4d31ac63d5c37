// TileAccumulator: hits in flat buffers, bucketed by pixel at collapse() time (counting sort),
// each pixel through the shared per-pixel engine (cluster.h). HitOrder::PixelByPixel skips the
// buffers: a pixel's hits go straight into the engine's input and are collapsed into a staged
// tile when the next pixel starts; collapse() hands the staged tile over by swapping buffers.
#include "cluster.h"
#include "op_support.h"

#include <deep/error.h>
#include <deep/sample_accumulator.h>

#include <algorithm>
#include <numeric>
#include <string>

namespace deep {
namespace {

std::string boxText(const Box2i& b) {
    return "[" + std::to_string(b.min.x) + "," + std::to_string(b.min.y) + " .. " +
           std::to_string(b.max.x) + "," + std::to_string(b.max.y) + "]";
}

std::size_t area(const Box2i& b) {
    return b.isEmpty() ? 0
                       : std::size_t(b.max.x - b.min.x + 1) * std::size_t(b.max.y - b.min.y + 1);
}

detail::HitLayout renderLayout(int channelCount) {
    detail::HitLayout l;
    l.alphaCount = 1;
    l.alphaType = {ChannelType::Float};
    l.valueAlpha.assign(std::size_t(channelCount), 0);
    l.valueType.assign(std::size_t(channelCount), ChannelType::Float);
    return l;
}

} // namespace

struct TileAccumulator::Impl {
    Impl(int channels, const CollapseOptions& options)
        : channelCount(channels), collapser(renderLayout(channels), options) {}
    int channelCount;
    detail::PixelCollapser collapser;
    // Hits, in addHit order.
    std::vector<std::uint32_t> pixel;
    std::vector<Mask> mask;
    std::vector<float> zf, zb, alpha, normal, values;
    std::vector<Flags> flags;
    std::vector<std::uint64_t> id;
    // Scratch.
    std::vector<std::uint32_t> start, order;
    detail::PixelHits hits;
    detail::PixelSamples samples;
    CollapseStats stats;
    // HitOrder::PixelByPixel: hits holds the current pixel's; staged the pixels before it.
    HitOrder hitOrder = HitOrder::Any;
    std::int64_t current = -1;  ///< tile pixel index of the hits in `hits`
    std::size_t offsetsSet = 0; ///< staged.offsets_[0, offsetsSet) are final
    std::uint64_t streamed = 0; ///< hits added to this tile
    detail::PixelStats streamStats;
    CollapsedTile staged;

    // Empties `out` (keeping its buffers) for `tile`'s samples.
    static void startTile(CollapsedTile& out, const Box2i& tile, int channels) {
        out.tile_ = tile;
        out.channelCount_ = channels;
        out.offsets_.assign(area(tile) + 1, 0);
        out.zf_.clear();
        out.zb_.clear();
        out.alpha_.clear();
        out.values_.clear();
        out.masks_.clear();
        out.flags_.clear();
        out.ids_.clear();
        out.hasId_.clear();
    }

    // Collapses `h`, the hits of tile pixel p, and appends its samples to `out`.
    void collapseInto(CollapsedTile& out, const detail::PixelHits& h, std::size_t p,
                      const Box2i& tile, detail::PixelStats& ps) {
        samples.clear();
        const std::size_t tw = std::size_t(tile.max.x - tile.min.x + 1);
        detail::collapsePixel(collapser, h, samples, ps, tile.min.x + int(p % tw),
                              tile.min.y + int(p / tw));
        const detail::PixelSamples& s = samples;
        out.zf_.insert(out.zf_.end(), s.zf.begin(), s.zf.end());
        out.zb_.insert(out.zb_.end(), s.zb.begin(), s.zb.end());
        out.masks_.insert(out.masks_.end(), s.mask.begin(), s.mask.end());
        out.flags_.insert(out.flags_.end(), s.flags.begin(), s.flags.end());
        out.alpha_.insert(out.alpha_.end(), s.alpha.begin(), s.alpha.end());
        out.values_.insert(out.values_.end(), s.value.begin(), s.value.end());
        for (std::uint32_t src : s.source) {
            const std::uint64_t hitId = h.id[src];
            out.ids_.push_back(hitId == detail::kNoId ? 0u : std::uint32_t(hitId));
            out.hasId_.push_back(hitId != detail::kNoId);
        }
    }

    // Staged offsets up to and including pixel p start at the staged sample count.
    void stageOffsetsThrough(std::size_t p) {
        for (; offsetsSet <= p; ++offsetsSet) staged.offsets_[offsetsSet] = staged.zf_.size();
    }

    // PixelByPixel: collapses the current pixel's hits into the staged tile.
    void finishPixel(const Box2i& tile) {
        if (current < 0) return;
        const std::size_t p = std::size_t(current);
        stageOffsetsThrough(p);
        if (hits.size()) collapseInto(staged, hits, p, tile, streamStats);
        hits.clear();
        current = -1;
    }

    void clearHits() {
        pixel.clear();
        mask.clear();
        zf.clear();
        zb.clear();
        alpha.clear();
        normal.clear();
        values.clear();
        flags.clear();
        id.clear();
        hits.clear();
        current = -1;
        offsetsSet = 0;
        streamed = 0;
        streamStats = {};
    }
};

TileAccumulator::TileAccumulator(const Box2i& tile, int channelCount,
                                 const CollapseOptions& options)
    : tile_(tile) {
    if (channelCount < 0) throw Error("TileAccumulator: negative channel count");
    impl_ = std::make_unique<Impl>(channelCount, options);
}

TileAccumulator::~TileAccumulator() = default;
TileAccumulator::TileAccumulator(TileAccumulator&&) noexcept = default;
TileAccumulator& TileAccumulator::operator=(TileAccumulator&&) noexcept = default;

void TileAccumulator::reset(const Box2i& tile, HitOrder order) {
    tile_ = tile;
    Impl& m = *impl_;
    m.clearHits();
    m.hitOrder = order;
    if (order == HitOrder::PixelByPixel) Impl::startTile(m.staged, tile_, m.channelCount);
}

void TileAccumulator::addHit(int x, int y, const Hit& h) {
    if (!tile_.intersects(Imath::V2i(x, y)))
        throw Error("TileAccumulator: hit at (" + std::to_string(x) + "," + std::to_string(y) +
                    ") is outside the tile " + boxText(tile_));
    Impl& m = *impl_;
    if (m.channelCount > 0 && !h.values) throw Error("TileAccumulator: hit without values");
    const int width = tile_.max.x - tile_.min.x + 1;
    if (m.hitOrder == HitOrder::PixelByPixel) {
        const std::int64_t p = std::int64_t(y - tile_.min.y) * width + (x - tile_.min.x);
        if (p != m.current) {
            if (p < m.current || (m.current < 0 && std::size_t(p) < m.offsetsSet))
                throw Error("TileAccumulator: hit at (" + std::to_string(x) + "," +
                            std::to_string(y) + ") after a later pixel of the tile " +
                            boxText(tile_) + " (HitOrder::PixelByPixel)");
            m.finishPixel(tile_);
            m.current = p;
        }
        detail::PixelHits& ph = m.hits;
        ph.mask.push_back(h.mask);
        ph.zf.push_back(h.zFront);
        ph.zb.push_back(h.zBack);
        ph.flags.push_back(h.flags);
        ph.id.push_back(h.id ? std::uint64_t(*h.id) : detail::kNoId);
        const std::array<float, 3> n =
            h.normal ? *h.normal : std::array<float, 3>{0.0f, 0.0f, 0.0f};
        for (float c : n) ph.normal.push_back(c);
        ph.alpha.push_back(h.alpha);
        // A few values a hit: pushed one by one (a range insert calls memmove for each hit).
        for (int c = 0; c < m.channelCount; ++c) ph.value.push_back(h.values[c]);
        ++m.streamed;
        return;
    }
    m.pixel.push_back(std::uint32_t((y - tile_.min.y) * width + (x - tile_.min.x)));
    m.mask.push_back(h.mask);
    m.zf.push_back(h.zFront);
    m.zb.push_back(h.zBack);
    m.alpha.push_back(h.alpha);
    m.flags.push_back(h.flags);
    m.id.push_back(h.id ? std::uint64_t(*h.id) : detail::kNoId);
    const std::array<float, 3> n = h.normal ? *h.normal : std::array<float, 3>{0.0f, 0.0f, 0.0f};
    m.normal.insert(m.normal.end(), n.begin(), n.end());
    if (m.channelCount > 0) m.values.insert(m.values.end(), h.values, h.values + m.channelCount);
}

std::size_t TileAccumulator::hitCount() const {
    return impl_->hitOrder == HitOrder::PixelByPixel ? std::size_t(impl_->streamed)
                                                     : impl_->pixel.size();
}

const CollapseStats& TileAccumulator::stats() const {
    return impl_->stats;
}

namespace {

void addStats(CollapseStats& s, const detail::PixelStats& ps, std::uint64_t in, std::uint64_t out) {
    s.inputSamples += in;
    s.outputSamples += out;
    s.copiedSamples += ps.copied;
    s.layeringRepairs += ps.repairs;
    s.limitMerges += ps.merges;
    s.pixelsOverLimit += ps.overLimit;
    s.maxMergeCost = std::max(s.maxMergeCost, ps.maxMergeCost);
}

} // namespace

void TileAccumulator::collapse(CollapsedTile& out) {
    Impl& m = *impl_;
    const std::size_t np = area(tile_), nh = m.pixel.size(), nc = std::size_t(m.channelCount);
    if (m.hitOrder == HitOrder::PixelByPixel) {
        m.finishPixel(tile_);
        m.stageOffsetsThrough(np);
        std::swap(out, m.staged); // out's old buffers stage the next tile
        addStats(m.stats, m.streamStats, m.streamed, out.zf_.size());
        m.clearHits();
        Impl::startTile(m.staged, tile_, m.channelCount);
        return;
    }
    Impl::startTile(out, tile_, m.channelCount);

    // Hits bucketed by pixel.
    m.start.assign(np + 1, 0);
    for (std::uint32_t p : m.pixel) ++m.start[p + 1];
    std::partial_sum(m.start.begin(), m.start.end(), m.start.begin());
    m.order.resize(nh);
    for (std::uint32_t i = 0; i < nh; ++i) m.order[m.start[m.pixel[i]]++] = i;
    for (std::size_t p = np; p > 0; --p) m.start[p] = m.start[p - 1];
    m.start[0] = 0;

    detail::PixelStats ps;
    for (std::size_t p = 0; p < np; ++p) {
        out.offsets_[p] = out.zf_.size();
        if (m.start[p] == m.start[p + 1]) continue;
        detail::PixelHits& h = m.hits;
        h.clear();
        for (std::uint32_t k = m.start[p]; k < m.start[p + 1]; ++k) {
            const std::uint32_t i = m.order[k];
            h.mask.push_back(m.mask[i]);
            h.zf.push_back(m.zf[i]);
            h.zb.push_back(m.zb[i]);
            h.flags.push_back(m.flags[i]);
            h.id.push_back(m.id[i]);
            h.normal.insert(h.normal.end(), &m.normal[3 * std::size_t(i)],
                            &m.normal[3 * std::size_t(i)] + 3);
            h.alpha.push_back(m.alpha[i]);
            h.value.insert(h.value.end(), m.values.begin() + std::ptrdiff_t(i * nc),
                           m.values.begin() + std::ptrdiff_t((i + 1) * nc));
        }
        m.collapseInto(out, h, p, tile_, ps);
    }
    out.offsets_[np] = out.zf_.size();
    addStats(m.stats, ps, nh, out.zf_.size());
    m.clearHits();
}

std::uint32_t CollapsedTile::sampleCount(int x, int y) const {
    return samples(x, y).count;
}

SampleRange CollapsedTile::samples(int x, int y) const {
    if (!tile_.intersects(Imath::V2i(x, y)))
        throw Error("CollapsedTile: pixel (" + std::to_string(x) + "," + std::to_string(y) +
                    ") is outside the tile " + boxText(tile_));
    const std::size_t p =
        std::size_t(y - tile_.min.y) * std::size_t(tile_.max.x - tile_.min.x + 1) +
        std::size_t(x - tile_.min.x);
    return {std::size_t(offsets_[p]), std::uint32_t(offsets_[p + 1] - offsets_[p])};
}

void CollapsedTile::writeCounts(const Box2i& dataWindow, std::uint32_t* counts) const {
    const int width = dataWindow.max.x - dataWindow.min.x + 1;
    for (int y = std::max(tile_.min.y, dataWindow.min.y);
         y <= std::min(tile_.max.y, dataWindow.max.y); ++y)
        for (int x = std::max(tile_.min.x, dataWindow.min.x);
             x <= std::min(tile_.max.x, dataWindow.max.x); ++x)
            counts[std::size_t(y - dataWindow.min.y) * std::size_t(width) +
                   std::size_t(x - dataWindow.min.x)] = sampleCount(x, y);
}

void CollapsedTile::writeSamples(DeepImage& image, const SampleLayout& layout) const {
    if (int(layout.valueChannels.size()) != channelCount_)
        throw Error("CollapsedTile: the layout names " +
                    std::to_string(layout.valueChannels.size()) + " value channels for " +
                    std::to_string(channelCount_) + " values");
    auto checkChannel = [&](int c, bool uintAllowed) {
        if (c < -1 || c >= image.channelCount())
            throw Error("CollapsedTile: no channel " + std::to_string(c));
        if (c >= 0 && !uintAllowed && image.channels()[std::size_t(c)].type == ChannelType::Uint)
            throw Error("CollapsedTile: channel " + image.channels()[std::size_t(c)].name +
                        " is UINT");
    };
    for (int c : layout.valueChannels) checkChannel(c, false);
    checkChannel(layout.alphaChannel, false);
    checkChannel(layout.idChannel, true);
    const Box2i& w = image.dataWindow();
    for (int y = std::max(tile_.min.y, w.min.y); y <= std::min(tile_.max.y, w.max.y); ++y)
        for (int x = std::max(tile_.min.x, w.min.x); x <= std::min(tile_.max.x, w.max.x); ++x) {
            const SampleRange src = samples(x, y), dst = image.samples(x, y);
            if (src.count != dst.count)
                throw Error("CollapsedTile: pixel (" + std::to_string(x) + "," + std::to_string(y) +
                            ") has " + std::to_string(dst.count) + " samples in the image, " +
                            std::to_string(src.count) + " in the tile");
            for (std::uint32_t k = 0; k < src.count; ++k) {
                const std::size_t i = src.begin + k, o = dst.begin + k;
                image.zFront()[o] = zf_[i];
                image.zBack()[o] = zb_[i];
                image.masks()[o] = masks_[i];
                image.flags()[o] = flags_[i];
                if (layout.alphaChannel >= 0)
                    image.channelData(layout.alphaChannel)[o] = detail::storedValue(
                        image.channels()[std::size_t(layout.alphaChannel)].type, alpha_[i]);
                for (int c = 0; c < channelCount_; ++c) {
                    const int ch = layout.valueChannels[std::size_t(c)];
                    if (ch < 0) continue;
                    image.channelData(ch)[o] = detail::storedValue(
                        image.channels()[std::size_t(ch)].type,
                        values_[i * std::size_t(channelCount_) + std::size_t(c)]);
                }
                if (layout.idChannel >= 0) {
                    if (image.channels()[std::size_t(layout.idChannel)].type == ChannelType::Uint)
                        image.uintData(layout.idChannel)[o] = ids_[i];
                    else
                        image.channelData(layout.idChannel)[o] = float(ids_[i]);
                }
            }
        }
}

DeepImage assembleDeepImage(const Box2i& dataWindow, std::vector<Channel> channels,
                            const SampleLayout& layout,
                            const std::vector<const CollapsedTile*>& tiles,
                            const RunOptions& options) {
    const int threads = options.threads;
    for (std::size_t i = 0; i < tiles.size(); ++i)
        for (std::size_t j = i + 1; j < tiles.size(); ++j)
            if (!tiles[i]->tile().isEmpty() && !tiles[j]->tile().isEmpty() &&
                tiles[i]->tile().intersects(tiles[j]->tile()))
                throw Error("assembleDeepImage: tiles " + boxText(tiles[i]->tile()) + " and " +
                            boxText(tiles[j]->tile()) + " overlap");
    DeepImage image(dataWindow, std::move(channels));
    std::vector<std::uint32_t> counts(image.pixelCount(), 0);
    for (const CollapsedTile* t : tiles) t->writeCounts(dataWindow, counts.data());
    image.setSampleCounts(counts);
    image.setHasMasks(true);
    image.setHasZBack(true);
    image.setState(DeepState::Sorted);
    detail::parallelFor(tiles.size(), threads, 1, [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) tiles[t]->writeSamples(image, layout);
    });
    return image;
}

} // namespace deep
