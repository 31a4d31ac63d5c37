// One pixel: set aside the hits that are never clustered, put the rest in the total order, form
// clusters, refine them by value, enforce layering, compute the stored samples, apply the limit,
// and append everything in depth order.
#include "cluster.h"
#include "deep/radix_sort.h"
#include "op_support.h"
#include "volume_bins.h"

#include <deep/mask.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

namespace deep::detail {
namespace {

template <typename T>
int compare(T a, T b) {
    return a < b ? -1 : b < a ? 1 : 0;
}

int compareFloats(const float* a, const float* b, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k)
        if (const int c = compare(detail::orderedBits(a[k]), detail::orderedBits(b[k]))) return c;
    return 0;
}

} // namespace

PixelCollapser::PixelCollapser(const HitLayout& layout, const CollapseOptions& options)
    : layout_(layout), options_(options), plan_(layout_), values_(layout_, plan_),
      meter_(values_.kernelScratch()), merger_(layout_, plan_), queue_(layout_, plan_) {
    samples_.alphaCount = layout_.alphaCount;
    samples_.valueCount = layout_.valueCount();
    // The exact greedy stays the reference: its merge costs bound the pixel's change.
    if (options_.maxSamples > 0 && options_.volumeBins && options_.search == CollapseSearch::Queue)
        binner_ = std::make_unique<VolumeBinner>();
}

PixelCollapser::~PixelCollapser() = default;

bool PixelCollapser::isValid(const PixelHits& hits, std::size_t i) const {
    const float zf = hits.zf[i], zb = hits.zb[i];
    if (!std::isfinite(zf) || !std::isfinite(zb) || zb < zf || isAdditive(hits.flags[i]))
        return false;
    const std::size_t na = std::size_t(layout_.alphaCount), nv = layout_.valueAlpha.size();
    const float* alpha = hits.alpha.data() + i * na;
    for (std::size_t a = 0; a < na; ++a)
        if (!(alpha[a] >= 0.0f && alpha[a] <= 1.0f)) return false;
    const float* value = hits.value.data() + i * nv;
    for (std::size_t v = 0; v < nv; ++v)
        if (!std::isfinite(value[v])) return false;
    return true;
}

template <int NA, int NV>
void PixelCollapser::validate(const PixelHits& hits, std::vector<std::uint8_t>& valid) const {
    const std::size_t n = hits.size();
    const std::size_t na = NA >= 0 ? std::size_t(NA) : std::size_t(layout_.alphaCount),
                      nv = NV >= 0 ? std::size_t(NV) : layout_.valueAlpha.size();
    valid.resize(n);
    const float *zf = hits.zf.data(), *zb = hits.zb.data();
    const float *alpha = hits.alpha.data(), *value = hits.value.data();
    // isValid's tests without early exits: each hit's in one pass of compares and ands.
    for (std::size_t i = 0; i < n; ++i) {
        bool ok = std::isfinite(zf[i]) & std::isfinite(zb[i]) & !(zb[i] < zf[i]) &
                  !isAdditive(hits.flags[i]);
        for (std::size_t a = 0; a < na; ++a)
            ok &= (alpha[i * na + a] >= 0.0f) & (alpha[i * na + a] <= 1.0f);
        for (std::size_t v = 0; v < nv; ++v) ok &= std::isfinite(value[i * nv + v]);
        valid[i] = ok;
    }
}

void PixelCollapser::order(const PixelHits& hits) {
    keep_.clear();
    copied_.clear();
    for (std::uint32_t i = 0; i < hits.size(); ++i)
        (isValid(hits, i) ? keep_ : copied_).push_back(i);
    const std::size_t na = std::size_t(layout_.alphaCount), nv = std::size_t(layout_.valueCount());
    // The order's first two keys packed in one integer, sorted beside the hit index; the rest
    // of the order only breaks ties of (Z, ZBack).
    depthKeys_.resize(keep_.size());
    for (std::size_t k = 0; k < keep_.size(); ++k) {
        const std::uint32_t i = keep_[k];
        depthKeys_[k] = {std::uint64_t(detail::orderedBits(hits.zf[i])) << 32 |
                             detail::orderedBits(hits.zb[i]),
                         i};
    }
    auto tieOrder = [&](std::uint32_t a, std::uint32_t b) {
        if (int c = compare(hits.flags[a], hits.flags[b])) return c < 0;
        if (int c = compare(hits.id[a], hits.id[b])) return c < 0;
        if (int c = compare(hits.mask[a], hits.mask[b])) return c < 0;
        if (int c = compareFloats(&hits.alpha[a * na], &hits.alpha[b * na], na)) return c < 0;
        if (int c = compareFloats(hits.value.data() + a * nv, hits.value.data() + b * nv, nv))
            return c < 0;
        if (int c = compareFloats(&hits.normal[3 * std::size_t(a)],
                                  &hits.normal[3 * std::size_t(b)], 3))
            return c < 0;
        return a < b; // identical hits: either order gives the same result
    };
    using DepthKey = std::pair<std::uint64_t, std::uint32_t>;
    if (depthKeys_.size() < kRadixOrderFrom) {
        std::sort(depthKeys_.begin(), depthKeys_.end(), [&](const DepthKey& a, const DepthKey& b) {
            return a.first != b.first ? a.first < b.first : tieOrder(a.second, b.second);
        });
    } else {
        // The order is total, so sorting by the key and then each run of one key by the rest
        // gives the same one; the media's bins give long runs of one depth (a hit a ray).
        radixSort(depthKeys_, depthScratch_, [](const DepthKey& k) { return k.first; });
        for (auto i = depthKeys_.begin(); i != depthKeys_.end();) {
            auto j = i + 1;
            while (j != depthKeys_.end() && j->first == i->first) ++j;
            if (j - i > 1)
                std::sort(i, j, [&](const DepthKey& a, const DepthKey& b) {
                    return tieOrder(a.second, b.second);
                });
            i = j;
        }
    }
    for (std::size_t k = 0; k < keep_.size(); ++k) keep_[k] = depthKeys_[k].second;
    const std::size_t n = keep_.size();
    OrderedHits& o = ordered_;
    o.hit = keep_;
    o.mask.resize(n);
    o.legacy.resize(n);
    o.zf.resize(n);
    o.zb.resize(n);
    o.flags.resize(n);
    o.id.resize(n);
    o.normal.resize(3 * n);
    o.alpha.resize(n * na);
    o.value.resize(n * nv);
    o.kernel.reset(plan_, n);
    for (std::size_t p = 0; p < n; ++p) {
        const std::size_t i = keep_[p];
        o.mask[p] = effectiveMask(hits.mask[i]);
        o.legacy[p] = hits.mask[i] == kMaskEmpty;
        o.zf[p] = hits.zf[i];
        o.zb[p] = hits.zb[i];
        o.flags[p] = hits.flags[i];
        o.id[p] = hits.id[i];
        const float* nrm = &hits.normal[3 * i];
        const double len =
            std::sqrt(double(nrm[0]) * nrm[0] + double(nrm[1]) * nrm[1] + double(nrm[2]) * nrm[2]);
        for (int k = 0; k < 3; ++k)
            o.normal[3 * p + std::size_t(k)] =
                len > 0.0 && std::isfinite(len) ? float(nrm[k] / len) : 0.0f;
        // data() + offset: with no colour channels (an alpha-only file) the arrays are empty.
        std::copy_n(hits.alpha.data() + i * na, na, o.alpha.data() + p * na);
        std::copy_n(hits.value.data() + i * nv, nv, o.value.data() + p * nv);
        o.kernel.set(plan_, p, o.zf[p], o.zb[p], o.flags[p], o.alpha.data() + p * na,
                     o.value.data() + p * nv, false);
    }
}

std::uint32_t PixelCollapser::collapse(const PixelHits& input, PixelSamples& out,
                                       PixelStats& stats) {
    const std::uint64_t maxPieces = options_.limits.maxPiecesPerPixel;
    if (maxPieces) {
        std::uint64_t pieces = 0;
        for (Mask m : input.mask) // one bit (a ray's hit): no count
            pieces += (m & (m - 1)) == 0 ? (m ? 1u : 64u) : std::uint64_t(bitCount(m));
        if (pieces > maxPieces) throw PieceLimitExceeded{maxPieces};
    }
    meter_.start(options_.limits.maxStepsPerPixel);
    const PixelHits* binned = nullptr;
    if (binner_) {
        if (layout_.alphaCount == 1 && layout_.valueAlpha.size() == 3) // RGBA, unrolled
            validate<1, 3>(input, valid_);
        else
            validate<-1, -1>(input, valid_);
        if (binner_->bin(input, valid_, layout_, options_, binned_, binnedSource_, meter_))
            binned = &binned_;
    }
    const PixelHits& hits = binned ? *binned : input;
    const std::size_t firstOut = out.size();
    order(hits);
    former_.form(ordered_, options_, formed_, meter_);
    ClusterList* clusters = &formed_;
    if (options_.colorTolerance || options_.alphaTolerance) {
        refineByValue(ordered_, options_, layout_, values_, formed_, refined_, refine_);
        clusters = &refined_;
    }
    const std::uint64_t repairs = former_.enforceLayering(ordered_, *clusters, meter_);
    stats.repairs += repairs;
    // The refinement's means hold while the layering split nothing (a split renumbers).
    const bool means = clusters == &refined_ && repairs == 0;
    const std::size_t nc = clusters->clusters.size();
    samples_.resize(nc);
    for (std::size_t c = 0; c < nc; ++c)
        values_.sample(ordered_, clusters->members(c), clusters->clusters[c].count,
                       clusters->clusters[c].flags, samples_, c,
                       means ? refine_.meanOf(c, layout_.outputCount()) : nullptr);
    const long limit = options_.maxSamples;
    if (limit > 0 && long(nc + copied_.size()) > limit) {
        const long left = limit - long(copied_.size());
        const double cost =
            options_.search == CollapseSearch::Queue
                ? queue_.merge(values_, ordered_, *clusters, samples_, left, stats.merges, meter_)
                : merger_.merge(ordered_, values_, *clusters, samples_, left, stats.merges, meter_);
        stats.maxMergeCost = std::max(stats.maxMergeCost, cost);
        if (long(samples_.size() + copied_.size()) > limit) ++stats.overLimit;
    }
    stats.copied += copied_.size();

    // Depth order over clusters (index < ns) and copied hits.
    const std::size_t ns = samples_.size(), total = ns + copied_.size();
    auto zf = [&](std::size_t k) { return k < ns ? samples_.zf[k] : hits.zf[copied_[k - ns]]; };
    auto zb = [&](std::size_t k) { return k < ns ? samples_.zb[k] : hits.zb[copied_[k - ns]]; };
    auto source = [&](std::size_t k) {
        return k < ns ? ordered_.hit[samples_.anchor[k]] : copied_[k - ns];
    };
    sortIndex_.resize(total);
    std::iota(sortIndex_.begin(), sortIndex_.end(), 0u);
    std::sort(sortIndex_.begin(), sortIndex_.end(), [&](std::uint32_t a, std::uint32_t b) {
        if (int c = compare(detail::orderedBits(zf(a)), detail::orderedBits(zf(b)))) return c < 0;
        if (int c = compare(detail::orderedBits(zb(a)), detail::orderedBits(zb(b)))) return c < 0;
        if (int c = compare(source(a), source(b))) return c < 0;
        return a < b;
    });
    const std::size_t na = std::size_t(layout_.alphaCount), nv = std::size_t(layout_.valueCount());
    for (std::uint32_t k : sortIndex_) {
        out.zf.push_back(zf(k));
        out.zb.push_back(zb(k));
        out.source.push_back(source(k));
        if (k < ns) {
            out.mask.push_back(samples_.mask[k]);
            out.flags.push_back(samples_.flags[k]);
            out.alpha.insert(out.alpha.end(), samples_.alphaAt(k), samples_.alphaAt(k) + na);
            out.value.insert(out.value.end(), samples_.valueAt(k), samples_.valueAt(k) + nv);
        } else {
            const std::size_t i = copied_[k - ns];
            out.mask.push_back(hits.mask[i]);
            out.flags.push_back(hits.flags[i]);
            out.alpha.insert(out.alpha.end(), &hits.alpha[i * na], &hits.alpha[i * na] + na);
            out.value.insert(out.value.end(), hits.value.data() + i * nv,
                             hits.value.data() + i * nv + nv);
        }
    }
    if (binned)
        for (std::size_t k = firstOut; k < out.source.size(); ++k)
            out.source[k] = binnedSource_[out.source[k]];
    return std::uint32_t(total);
}

std::uint32_t collapsePixel(PixelCollapser& collapser, const PixelHits& hits, PixelSamples& out,
                            PixelStats& stats, int x, int y) {
    try {
        return collapser.collapse(hits, out, stats);
    } catch (const PieceLimitExceeded& e) {
        throwOverWorkLimit("collapse: ", x, y, hits.size(),
                           piecesOverLimit(e.limit, " (a sample's subpixels)"));
    } catch (const StepLimitExceeded& e) {
        throwOverWorkLimit("collapse: ", x, y, hits.size(), stepsOverLimit(e.limit));
    }
}

} // namespace deep::detail
