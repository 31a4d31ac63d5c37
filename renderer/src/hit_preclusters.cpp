#include "hit_preclusters.h"

#include <deep/mask.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace render {

void HitPreclusters::configure(const deep::CollapseOptions& o, int valueCount, bool enable) {
    valueCount_ = valueCount;
    byId_ = o.byId;
    depthRelative_ = o.depthRelative;
    depthTol_ = o.depthTolerance ? double(*o.depthTolerance) : 0.0;
    // Without a depth key any two hits may cluster; the normal key compares with the cluster's
    // nearest hit, which arrival order does not know; K merges by per-subpixel detail.
    enabled_ =
        enable && o.depthTolerance && depthTol_ > 0.0 && !o.normalTolerance && o.maxSamples <= 0;
    alphaKey_ = o.alphaTolerance.has_value();
    alphaTol_ = alphaKey_ ? std::max(0.0, double(*o.alphaTolerance)) : 0.0;
    colorKey_ = o.colorTolerance.has_value();
    colorTol_ = colorKey_ ? std::max(0.0, double(*o.colorTolerance)) : 0.0;
    clusters_.clear();
    folded_.clear();
    foldedValues_.clear();
    foldedNormals_.clear();
    passed_.clear();
    saved_ = 0;
    last_ = 0;
}

// A hit the collapse clusters by its keys (not copied aside): a valid point hit of a plain hard
// surface over some subpixels.
bool HitPreclusters::foldable(const deep::Hit& h) const {
    if (h.flags != deep::kFlagHardSurface || h.mask == 0) return false;
    if (!std::isfinite(h.zFront) || h.zBack != h.zFront) return false;
    if (!(h.alpha >= 0.0f && h.alpha <= 1.0f)) return false;
    for (int v = 0; v < valueCount_; ++v)
        if (!std::isfinite(h.values[v])) return false;
    return true;
}

bool HitPreclusters::joins(std::size_t c, const deep::Hit& h) const {
    const Cluster& k = clusters_[c];
    if (k.flags != h.flags || (k.mask & h.mask) != 0) return false;
    if (byId_ && (k.hasId != h.id.has_value() || (k.hasId && k.id != *h.id))) return false;
    // The collapse's depth key (cluster_form.cpp): every depth within the tolerance of the
    // nearest one.
    const double lo = std::min(k.lo, h.zFront), hi = std::max(k.hi, h.zFront);
    if (hi - lo > (depthRelative_ ? depthTol_ * std::fabs(lo) : depthTol_)) return false;
    const std::size_t nv = std::size_t(valueCount_) + 1;
    const double* clo = &lo_[c * nv];
    const double* chi = &hi_[c * nv];
    if (alphaKey_) {
        const double a = h.alpha;
        if (std::max(chi[nv - 1], a) - std::min(clo[nv - 1], a) > alphaTol_) return false;
    }
    if (colorKey_)
        for (std::size_t v = 0; v + 1 < nv; ++v) {
            const double x = h.values[v];
            if (std::max(chi[v], x) - std::min(clo[v], x) > colorTol_) return false;
        }
    return true;
}

void HitPreclusters::add(deep::TileAccumulator& acc, int x, int y, const deep::Hit& h) {
    if (enabled_ && foldable(h)) {
        fold(h);
        return;
    }
    passed_.push_back({h.zFront, h.zBack});
    acc.addHit(x, y, h);
}

void HitPreclusters::fold(const deep::Hit& h) {
    const std::size_t n = clusters_.size(), nv = std::size_t(valueCount_) + 1;
    std::size_t c = n;
    if (last_ < n && joins(last_, h))
        c = last_;
    else
        for (std::size_t k = 0; k < n; ++k)
            if (k != last_ && joins(k, h)) {
                c = k;
                break;
            }
    const std::uint32_t w = std::uint32_t(deep::bitCount(h.mask));
    if (c == n) {
        Cluster k;
        k.mask = h.mask;
        k.lo = k.hi = h.zFront;
        k.flags = h.flags;
        k.hasId = h.id.has_value();
        k.id = h.id.value_or(0);
        k.first = std::uint32_t(folded_.size());
        clusters_.push_back(k);
        sum_.resize(clusters_.size() * nv);
        lo_.resize(clusters_.size() * nv);
        hi_.resize(clusters_.size() * nv);
        std::fill_n(&sum_[c * nv], nv, 0.0);
        std::fill_n(&lo_[c * nv], nv, std::numeric_limits<double>::infinity());
        std::fill_n(&hi_[c * nv], nv, -std::numeric_limits<double>::infinity());
    }
    Cluster& k = clusters_[c];
    k.mask |= h.mask;
    k.lo = std::min(k.lo, h.zFront);
    k.hi = std::max(k.hi, h.zFront);
    ++k.count;
    k.weight += w;
    // Products of a float and a small count, summed in double: exact for the values a
    // renderer gives (so the order of the sum does not matter), like the collapse's own mean.
    double* s = &sum_[c * nv];
    double* lo = &lo_[c * nv];
    double* hi = &hi_[c * nv];
    const double a = h.alpha;
    for (std::size_t v = 0; v + 1 < nv; ++v) s[v] += double(w) * double(h.values[v]);
    s[nv - 1] += double(w) * a;
    lo[nv - 1] = std::min(lo[nv - 1], a);
    hi[nv - 1] = std::max(hi[nv - 1], a);
    if (colorKey_) // ranges of the colour values only where a tolerance checks them
        for (std::size_t v = 0; v + 1 < nv; ++v) {
            lo[v] = std::min(lo[v], double(h.values[v]));
            hi[v] = std::max(hi[v], double(h.values[v]));
        }
    last_ = c;
    // Fields written in place (a whole struct built first and copied stalls on its store).
    // (emplace_back, not resize: resize is a call a hit, emplace_back inlines while the
    // capacity lasts.)
    Folded& f = folded_.emplace_back();
    f.mask = h.mask;
    f.z = h.zFront;
    f.alpha = h.alpha;
    f.cluster = std::uint32_t(c);
    f.hasNormal = h.normal.has_value();
    // Pushed one by one: a resize or a range insert is a call a hit for a few floats.
    for (int v = 0; v < valueCount_; ++v) foldedValues_.push_back(h.values[v]);
    for (int c = 0; c < 3; ++c) foldedNormals_.push_back(h.normal ? (*h.normal)[c] : 0.0f);
}

// Whether two depth ranges come within the depth tolerance of each other (the tolerance of the
// larger |depth|: at least what the collapse allows a cluster reaching from either).
bool HitPreclusters::near(double lo1, double hi1, double lo2, double hi2) const {
    const double m =
        depthRelative_
            ? depthTol_ * std::max({std::fabs(lo1), std::fabs(hi1), std::fabs(lo2), std::fabs(hi2)})
            : depthTol_;
    return hi2 >= lo1 - m && lo2 <= hi1 + m;
}

std::uint32_t HitPreclusters::root(std::uint32_t c) {
    while (parent_[c] != c) c = parent_[c] = parent_[parent_[c]];
    return c;
}

// Folded hit i as it came; returns 1 (hits added).
std::size_t HitPreclusters::emitHit(deep::TileAccumulator& acc, int x, int y, std::size_t i) {
    const Folded& f = folded_[i];
    const Cluster& k = clusters_[f.cluster];
    deep::Hit h;
    h.mask = f.mask;
    h.zFront = h.zBack = f.z;
    h.alpha = f.alpha;
    h.values = foldedValues_.data() + i * std::size_t(valueCount_);
    h.flags = k.flags;
    if (k.hasId) h.id = k.id;
    if (f.hasNormal) {
        const float* nrm = &foldedNormals_[3 * i];
        h.normal = std::array<float, 3>{nrm[0], nrm[1], nrm[2]};
    }
    acc.addHit(x, y, h);
    return 1;
}

// A merged hit's depths, mask, flags and id; its normal is the first folded hit's.
deep::Hit HitPreclusters::shapeOf(deep::Mask mask, float lo, float hi, const Cluster& key,
                                  std::uint32_t first) const {
    deep::Hit h;
    h.mask = mask;
    h.zFront = lo;
    h.zBack = hi;
    h.flags = key.flags;
    if (key.hasId) h.id = key.id;
    if (folded_[first].hasNormal) {
        const float* nrm = &foldedNormals_[3 * std::size_t(first)];
        h.normal = std::array<float, 3>{nrm[0], nrm[1], nrm[2]};
    }
    return h;
}

// A cluster of several hits as one: `shape` has its subpixels, depth range, flags, id and
// normal; alpha and values are the weighted sums over the subpixel count, rounded once.
void HitPreclusters::emitMean(deep::TileAccumulator& acc, int x, int y, const deep::Hit& shape,
                              const double* sum, double weight) {
    const std::size_t nv = std::size_t(valueCount_) + 1;
    out_.resize(nv);
    for (std::size_t v = 0; v < nv; ++v) out_[v] = float(sum[v] / weight);
    deep::Hit h = shape;
    h.alpha = out_[nv - 1];
    h.values = out_.data();
    acc.addHit(x, y, h);
}

// The collapse's sweep over hits[0..n) (folded hits of one exact group): in depth order, each
// hit joins the first open cluster of its key within the depth tolerance of its nearest depth,
// clusters close once out of reach. Gives the hits back unchanged when a cluster spreads beyond the
// alpha or colour tolerance (the collapse would split it). Returns the hits added.
std::size_t HitPreclusters::emitGroup(deep::TileAccumulator& acc, int x, int y,
                                      const std::uint32_t* hits, std::size_t n) {
    const std::size_t nv = std::size_t(valueCount_) + 1;
    byDepth_.clear();
    for (std::size_t i = 0; i < n; ++i) byDepth_.push_back({folded_[hits[i]].z, hits[i]});
    std::sort(byDepth_.begin(), byDepth_.end(),
              [](const std::pair<float, std::uint32_t>& a,
                 const std::pair<float, std::uint32_t>& b) { return a.first < b.first; });
    auto tolerance = [&](float lo) {
        return depthRelative_ ? depthTol_ * std::fabs(double(lo)) : depthTol_;
    };
    formed_.clear();
    open_.clear();
    formedSum_.clear();
    formedLo_.clear();
    formedHi_.clear();
    for (const auto& [z, i] : byDepth_) {
        std::size_t w = 0;
        for (std::uint32_t k : open_)
            if (double(z) - double(formed_[k].lo) <= tolerance(formed_[k].lo)) open_[w++] = k;
        open_.resize(w);
        const Folded& f = folded_[i];
        const std::uint32_t key = keyOf_[f.cluster];
        std::size_t k = formed_.size();
        for (std::uint32_t o : open_)
            if (formed_[o].key == key) {
                k = o;
                break;
            }
        if (k == formed_.size()) {
            formed_.push_back({z, z, 0, i, 0, 0, key});
            open_.push_back(std::uint32_t(k));
            formedSum_.resize(formedSum_.size() + nv, 0.0);
            formedLo_.resize(formedLo_.size() + nv, std::numeric_limits<double>::infinity());
            formedHi_.resize(formedHi_.size() + nv, -std::numeric_limits<double>::infinity());
        }
        Formed& c = formed_[k];
        c.hi = z;
        c.mask |= f.mask;
        ++c.count;
        const std::uint32_t wt = std::uint32_t(deep::bitCount(f.mask));
        c.weight += wt;
        const float* values = foldedValues_.data() + std::size_t(i) * std::size_t(valueCount_);
        for (std::size_t v = 0; v < nv; ++v) {
            const double x = v + 1 < nv ? double(values[v]) : double(f.alpha);
            formedSum_[k * nv + v] += double(wt) * x;
            formedLo_[k * nv + v] = std::min(formedLo_[k * nv + v], x);
            formedHi_[k * nv + v] = std::max(formedHi_[k * nv + v], x);
        }
    }
    for (std::size_t k = 0; k < formed_.size(); ++k) {
        const double* lo = &formedLo_[k * nv];
        const double* hi = &formedHi_[k * nv];
        bool fits = !alphaKey_ || hi[nv - 1] - lo[nv - 1] <= alphaTol_;
        for (std::size_t v = 0; colorKey_ && fits && v + 1 < nv; ++v)
            fits = hi[v] - lo[v] <= colorTol_;
        if (!fits) {
            for (std::size_t i = 0; i < n; ++i) emitHit(acc, x, y, hits[i]);
            return n;
        }
    }
    for (std::size_t k = 0; k < formed_.size(); ++k) {
        const Formed& c = formed_[k];
        if (c.count == 1) {
            emitHit(acc, x, y, c.first);
            continue;
        }
        const Cluster& key = clusters_[folded_[c.first].cluster];
        emitMean(acc, x, y, shapeOf(c.mask, c.lo, c.hi, key, c.first), &formedSum_[k * nv],
                 double(c.weight));
    }
    return formed_.size();
}

void HitPreclusters::flush(deep::TileAccumulator& acc, int x, int y) {
    const std::size_t n = clusters_.size(), nv = std::size_t(valueCount_) + 1;
    // Groups: pre-clusters joined when near one another (by increasing nearest depth, a pair is
    // only compared while the second could still be near the first).
    parent_.resize(n);
    order_.resize(n);
    double reach = depthRelative_ ? 0.0 : depthTol_; // at least any pair's tolerance
    for (std::uint32_t c = 0; c < n; ++c) {
        parent_[c] = order_[c] = c;
        if (depthRelative_)
            reach = std::max(reach, depthTol_ * std::max(std::fabs(double(clusters_[c].lo)),
                                                         std::fabs(double(clusters_[c].hi))));
    }
    std::sort(order_.begin(), order_.end(),
              [&](std::uint32_t a, std::uint32_t b) { return clusters_[a].lo < clusters_[b].lo; });
    for (std::size_t a = 0; a < n; ++a) {
        const Cluster& i = clusters_[order_[a]];
        for (std::size_t b = a + 1;
             b < n && double(clusters_[order_[b]].lo) <= double(i.hi) + reach; ++b) {
            const Cluster& j = clusters_[order_[b]];
            if (near(i.lo, i.hi, j.lo, j.hi)) parent_[root(order_[a])] = root(order_[b]);
        }
    }
    groups_.assign(n, Group{});
    rootOf_.resize(n);
    keyOf_.resize(n);
    keys_.clear();
    for (std::uint32_t c = 0; c < n; ++c) {
        const Cluster& k = clusters_[c];
        const std::uint32_t r = rootOf_[c] = root(c);
        Group& g = groups_[r];
        if (g.clusters == 0) {
            g.lo = k.lo;
            g.hi = k.hi;
        } else {
            g.lo = std::min(g.lo, k.lo);
            g.hi = std::max(g.hi, k.hi);
        }
        ++g.clusters;
        // The group's keys: each key's pre-clusters on disjoint subpixels.
        std::size_t e = 0;
        while (e < keys_.size() && !(keys_[e].group == r && keys_[e].flags == k.flags &&
                                     keys_[e].hasId == k.hasId && keys_[e].id == k.id))
            ++e;
        if (e == keys_.size()) {
            keys_.push_back({r, k.flags, k.hasId, k.id, k.mask, k.lo, k.hi});
        } else {
            Key& key = keys_[e];
            if (key.mask & k.mask) g.exact = false;
            key.mask |= k.mask;
            key.lo = std::min(key.lo, k.lo);
            key.hi = std::max(key.hi, k.hi);
        }
        keyOf_[c] = std::uint32_t(e);
    }
    // Several keys in a group: their depth ranges strictly apart, so that no cluster of one meets
    // a cluster of another in the layering rule (wherever they share subpixels).
    for (std::size_t a = 0; a < keys_.size(); ++a)
        for (std::size_t b = a + 1; b < keys_.size(); ++b)
            if (keys_[a].group == keys_[b].group &&
                !(keys_[a].hi < keys_[b].lo || keys_[b].hi < keys_[a].lo))
                groups_[keys_[a].group].exact = false;
    // Alone in depth: no hit that was not folded comes near.
    for (const Range& p : passed_)
        for (std::uint32_t c = 0; c < n; ++c)
            if (rootOf_[c] == c && groups_[c].exact &&
                near(groups_[c].lo, groups_[c].hi, p.lo, p.hi))
                groups_[c].exact = false;
    // The folded hits by group.
    start_.assign(n + 1, 0);
    for (const Folded& f : folded_) ++start_[rootOf_[f.cluster] + 1];
    for (std::size_t c = 0; c < n; ++c) start_[c + 1] += start_[c];
    members_.resize(folded_.size());
    for (std::uint32_t i = 0; i < folded_.size(); ++i)
        members_[start_[rootOf_[folded_[i].cluster]]++] = i;
    std::size_t added = 0, begin = 0;
    for (std::uint32_t c = 0; c < n; ++c) {
        if (rootOf_[c] != c) continue;
        const std::size_t end = start_[c]; // after the fill, start_[c] is the group's end
        const Group& g = groups_[c];
        if (!g.exact) {
            for (std::size_t i = begin; i < end; ++i) added += emitHit(acc, x, y, members_[i]);
        } else if (g.clusters == 1) { // all within the tolerance of its nearest depth: one cluster
            const Cluster& k = clusters_[c];
            if (k.count == 1) {
                added += emitHit(acc, x, y, k.first);
            } else {
                emitMean(acc, x, y, shapeOf(k.mask, k.lo, k.hi, k, k.first), &sum_[c * nv],
                         double(k.weight));
                ++added;
            }
        } else {
            added += emitGroup(acc, x, y, members_.data() + begin, end - begin);
        }
        begin = end;
    }
    saved_ += folded_.size() - added;
    clusters_.clear();
    folded_.clear();
    foldedValues_.clear();
    foldedNormals_.clear();
    passed_.clear();
    last_ = 0;
}

} // namespace render
