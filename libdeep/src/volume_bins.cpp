#include "volume_bins.h"

#include <deep/sample_split.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

namespace deep::detail {
namespace {

// Below this many candidates a pixel is left to the clustering and the queue alone.
constexpr std::size_t kMinCandidates = 64;
// Depth bins a pixel: K / 4, so that each bin may keep about 4 groups of differing alpha (measured
// on the fog frame: K / 4 bins give 0.4x the flattened error of K bins merged down to K).
constexpr int kBinsPerLimit = 4;
// Sub-bins a bin where pieces overlap in a subpixel (each composited as coincident volumes).
constexpr int kFineBins = 8;
// Optical depth that stands for an opaque piece.
constexpr double kOpaqueDepth = 50.0;

std::uint32_t orderedBits(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

int compareFloats(const float* a, const float* b, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t x = orderedBits(a[k]), y = orderedBits(b[k]);
        if (x != y) return x < y ? -1 : 1;
    }
    return 0;
}

// The part of a log sample with log1p(-alpha) = logT between fractions of its depth range dx
// apart: as splitFraction (sample_split.h) with the logarithm computed once a hit.
SplitAlpha logPart(double alpha, double logT, double dx) {
    if (alpha >= 1.0) return {1.0, 1.0};
    if (alpha < double(FLT_MIN)) return {alpha * dx, dx};
    const double part = -std::expm1(dx * logT);
    return {part, part / alpha};
}

} // namespace

bool VolumeBinner::candidate(const PixelHits& hits, std::size_t i, const CollapseOptions& options) {
    const Flags f = hits.flags[i];
    if ((f & ~kFlagMatte) != 0 || !(hits.zb[i] > hits.zf[i])) return false;
    if (options.normalTolerance) {
        const float* n = &hits.normal[3 * i];
        if (n[0] != 0.0f || n[1] != 0.0f || n[2] != 0.0f) return false;
    }
    return true;
}

void VolumeBinner::boundaries(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                              int bins, WorkMeter& meter) {
    // Runs of touching or overlapping candidates.
    runs_.clear();
    for (std::uint32_t i : cand_) runs_.emplace_back(hits.zf[i], hits.zb[i]);
    auto byFirst = [](const auto& x, const auto& y) { return x.first < y.first; };
    if (!std::is_sorted(runs_.begin(), runs_.end(), byFirst))
        std::sort(runs_.begin(), runs_.end(), byFirst);
    std::size_t r = 0;
    for (std::size_t k = 1; k < runs_.size(); ++k) {
        if (runs_[k].first <= runs_[r].second)
            runs_[r].second = std::max(runs_[r].second, runs_[k].second);
        else
            runs_[++r] = runs_[k];
    }
    runs_.resize(r + 1);
    bound_.clear();
    for (const auto& run : runs_) {
        bound_.push_back(run.first);
        bound_.push_back(run.second);
    }
    // Every other hit's depths inside a run.
    for (std::size_t i = 0; i < hits.size(); ++i) {
        if (!valid[i] || binned_[i]) continue;
        for (const double z : {double(hits.zf[i]), double(hits.zb[i])}) {
            auto it = std::upper_bound(runs_.begin(), runs_.end(), std::make_pair(z, 0.0), byFirst);
            if (it != runs_.begin() && z < std::prev(it)->second && z > std::prev(it)->first)
                bound_.push_back(z);
        }
    }
    // Quantiles of the optical depth (box-filtered over the subpixels, uniform in each hit).
    const int na = int(logT_.size() / cand_.size());
    events_.clear();
    backs_.clear();
    double total = 0.0;
    for (std::size_t k = 0; k < cand_.size(); ++k) {
        const std::uint32_t i = cand_[k];
        double tau = na ? 0.0 : 1.0;
        for (int a = 0; a < na; ++a) tau = std::max(tau, -logT_[k * std::size_t(na) + a]);
        tau = std::min(tau, 16.0) * bitCount(effectiveMask(hits.mask[i])) / 64.0;
        const double zf = hits.zf[i], zb = hits.zb[i], density = tau / (zb - zf);
        events_.emplace_back(zf, density);
        backs_.emplace_back(zb, -density);
        total += tau;
    }
    if (!std::is_sorted(events_.begin(), events_.end(), byFirst))
        std::sort(events_.begin(), events_.end(), byFirst);
    std::sort(backs_.begin(), backs_.end(), byFirst);
    const std::size_t fronts = events_.size();
    events_.insert(events_.end(), backs_.begin(), backs_.end());
    std::inplace_merge(events_.begin(), events_.begin() + std::ptrdiff_t(fronts), events_.end(),
                       byFirst);
    meter.add(events_.size() + hits.size());
    if (total > 0.0 && bins > 1) {
        double cum = 0.0, slope = 0.0, z = events_.front().first;
        int next = 1;
        for (const auto& [ze, d] : events_) {
            const double grown = cum + slope * (ze - z);
            while (next < bins && slope > 0.0 && total * next / bins < grown) {
                const double at = z + (total * next / bins - cum) / slope;
                if (at > z && at < ze) bound_.push_back(at);
                ++next;
            }
            cum = grown;
            z = ze;
            slope = std::max(0.0, slope + d);
        }
    }
    std::sort(bound_.begin(), bound_.end());
    bound_.erase(std::unique(bound_.begin(), bound_.end()), bound_.end());
}

bool VolumeBinner::accumulate(const PixelHits& hits, const HitLayout& layout, std::size_t begin,
                              std::size_t end, WorkMeter& meter) {
    bool overlapped = false;
    const int na = layout.alphaCount, nv = layout.valueCount();
    const std::size_t nb = bound_.size() - 1;
    std::fill(covered_.begin(), covered_.begin() + std::ptrdiff_t(nb), Mask(0));
    std::vector<double>& part = sum_;
    part.resize(std::size_t(na + nv));
    lo_.resize(std::size_t(na));
    tau_.resize(std::size_t(na));
    hazard_.resize(std::size_t(nv));
    additive_.resize(std::size_t(nv));
    for (std::size_t k = begin; k < end; ++k) {
        const std::uint32_t i = cand_[k];
        const double zf = hits.zf[i], zb = hits.zb[i], len = zb - zf;
        const Mask mask = effectiveMask(hits.mask[i]);
        const bool legacy = hits.mask[i] == kMaskEmpty;
        const int bits = bitCount(mask);
        const float* alpha = &hits.alpha[i * std::size_t(na)];
        const float* value = hits.value.data() + i * std::size_t(nv);
        std::size_t j =
            std::size_t(std::upper_bound(bound_.begin(), bound_.end(), zf) - bound_.begin()) - 1;
        for (; j < nb && bound_[j] < zb; ++j) {
            const double u = std::max(zf, bound_[j]), v = std::min(zb, bound_[j + 1]);
            if (!(v > u)) continue;
            const double dx = (v - u) / len;
            for (int a = 0; a < na; ++a) {
                const SplitAlpha s = logPart(std::clamp(double(alpha[a]), 0.0, 1.0),
                                             logT_[k * std::size_t(na) + a], dx);
                part[std::size_t(a)] = s.alpha;
                lo_[std::size_t(a)] = s.colorFactor;
            }
            for (int c = 0; c < nv; ++c) {
                const int g = layout.valueAlpha[std::size_t(c)];
                part[std::size_t(na + c)] = value[c] * (g >= 0 ? lo_[std::size_t(g)] : dx);
            }
            meter.add(std::uint64_t(bits));
            // Optical depth per alpha, and each value's colour per unit of it (additive where
            // its alpha is 0).
            for (int a = 0; a < na; ++a)
                tau_[std::size_t(a)] = part[std::size_t(a)] >= 1.0
                                           ? kOpaqueDepth
                                           : -dx * logT_[k * std::size_t(na) + std::size_t(a)];
            for (int c = 0; c < nv; ++c) {
                const int g = layout.valueAlpha[std::size_t(c)];
                const bool weighted = g >= 0 && part[std::size_t(g)] > 0.0;
                hazard_[std::size_t(c)] =
                    weighted
                        ? tau_[std::size_t(g)] * part[std::size_t(na + c)] / part[std::size_t(g)]
                        : 0.0;
                additive_[std::size_t(c)] = weighted ? 0.0 : part[std::size_t(na + c)];
            }
            for (Mask m = mask; m; m &= m - 1) {
                const int s = __builtin_ctzll(m);
                double* e = &acc_[(j * kSubpixelCount + std::size_t(s)) * stride_];
                double* et = e + 2 + na + nv;
                double* eh = et + na;
                double* ed = eh + nv;
                const Mask bit = Mask(1) << s;
                if (!(covered_[j] & bit)) {
                    covered_[j] |= bit;
                    legacy_[j] = legacy ? (legacy_[j] | bit) : (legacy_[j] & ~bit);
                    first_[j * kSubpixelCount + std::size_t(s)] = std::uint32_t(k);
                    e[0] = u;
                    e[1] = v;
                    std::copy(part.begin(), part.end(), e + 2);
                    std::copy(tau_.begin(), tau_.end(), et);
                    std::copy(hazard_.begin(), hazard_.end(), eh);
                    std::copy(additive_.begin(), additive_.end(), ed);
                    ed[nv] = 0.0;
                    continue;
                }
                if (!legacy) legacy_[j] &= ~bit;
                if (u < e[1]) ed[nv] = 1.0; // overlaps a piece before it here
                e[0] = std::min(e[0], u);
                e[1] = std::max(e[1], v);
                double* ea = e + 2;
                double* ev = e + 2 + na;
                for (int c = 0; c < nv; ++c) {
                    const int g = layout.valueAlpha[std::size_t(c)];
                    ev[c] += (g >= 0 ? 1.0 - ea[g] : 1.0) * part[std::size_t(na + c)];
                    eh[c] += hazard_[std::size_t(c)];
                    ed[c] += additive_[std::size_t(c)];
                }
                for (int a = 0; a < na; ++a) {
                    ea[a] += (1.0 - ea[a]) * part[std::size_t(a)];
                    et[a] += tau_[std::size_t(a)];
                }
            }
        }
    }
    // Where pieces overlapped, their colour is the coincident volumes' (hazards add, colour
    // shared by optical depth), not front over back.
    for (std::size_t j = 0; j < nb; ++j)
        for (Mask m = covered_[j]; m; m &= m - 1) {
            double* e = &acc_[(j * kSubpixelCount + std::size_t(__builtin_ctzll(m))) * stride_];
            const double* et = e + 2 + na + nv;
            const double* eh = et + na;
            const double* ed = eh + nv;
            if (ed[nv] == 0.0) continue;
            overlapped = true;
            for (int c = 0; c < nv; ++c) {
                const int g = layout.valueAlpha[std::size_t(c)];
                e[2 + na + c] = ed[c] + (g >= 0 && et[g] > 0.0 ? e[2 + g] * eh[c] / et[g] : 0.0);
            }
        }
    return overlapped;
}

void VolumeBinner::refine(WorkMeter& meter) {
    coarse_ = bound_;
    bound_.clear();
    for (std::size_t j = 0; j + 1 < coarse_.size(); ++j)
        for (int f = 0; f < kFineBins; ++f)
            bound_.push_back(coarse_[j] + (coarse_[j + 1] - coarse_[j]) * f / kFineBins);
    bound_.push_back(coarse_.back());
    meter.add(bound_.size());
}

void VolumeBinner::fold(const HitLayout& layout) {
    const int na = layout.alphaCount, nv = layout.valueCount();
    const std::size_t nb = coarse_.size() - 1;
    if (foldAcc_.size() < acc_.size()) foldAcc_.resize(acc_.size());
    foldCovered_.assign(nb, 0);
    foldLegacy_.assign(nb, 0);
    if (foldFirst_.size() < first_.size()) foldFirst_.resize(first_.size());
    for (std::size_t j = 0; j < nb; ++j)
        for (int f = 0; f < kFineBins; ++f) {
            const std::size_t fine = j * std::size_t(kFineBins) + std::size_t(f);
            for (Mask m = covered_[fine]; m; m &= m - 1) {
                const int s = __builtin_ctzll(m);
                const Mask bit = Mask(1) << s;
                const double* b = &acc_[(fine * kSubpixelCount + std::size_t(s)) * stride_];
                double* e = &foldAcc_[(j * kSubpixelCount + std::size_t(s)) * stride_];
                const std::uint32_t first = first_[fine * kSubpixelCount + std::size_t(s)];
                if (!(foldCovered_[j] & bit)) {
                    foldCovered_[j] |= bit;
                    foldLegacy_[j] |= legacy_[fine] & bit;
                    foldFirst_[j * kSubpixelCount + std::size_t(s)] = first;
                    std::copy(b, b + 2 + na + nv, e);
                    continue;
                }
                // Sub-bins are apart in depth: front over back.
                if (!(legacy_[fine] & bit)) foldLegacy_[j] &= ~bit;
                std::uint32_t& ef = foldFirst_[j * kSubpixelCount + std::size_t(s)];
                ef = std::min(ef, first);
                e[0] = std::min(e[0], b[0]);
                e[1] = std::max(e[1], b[1]);
                for (int c = 0; c < nv; ++c) {
                    const int g = layout.valueAlpha[std::size_t(c)];
                    e[2 + na + c] += (g >= 0 ? 1.0 - e[2 + g] : 1.0) * b[2 + na + c];
                }
                for (int a = 0; a < na; ++a) e[2 + a] += (1.0 - e[2 + a]) * b[2 + a];
            }
        }
    std::swap(acc_, foldAcc_);
    std::swap(first_, foldFirst_);
    std::swap(bound_, coarse_);
    std::copy(foldCovered_.begin(), foldCovered_.end(), covered_.begin());
    std::copy(foldLegacy_.begin(), foldLegacy_.end(), legacy_.begin());
}

void VolumeBinner::group(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
                         WorkMeter& meter) {
    const int na = layout.alphaCount, nv = layout.valueCount(), nout = na + nv;
    const std::size_t nb = bound_.size() - 1;
    const bool byAlpha = options.alphaTolerance.has_value() && na > 0;
    const bool byColor = options.colorTolerance.has_value() && nv > 0;
    lo_.resize(std::size_t(nout));
    hi_.resize(std::size_t(nout));
    for (std::size_t j = 0; j < nb; ++j) {
        if (!covered_[j]) continue;
        order_.clear();
        for (Mask m = covered_[j]; m; m &= m - 1) order_.push_back(__builtin_ctzll(m));
        auto entry = [&](int s) { return &acc_[(j * kSubpixelCount + std::size_t(s)) * stride_]; };
        // Sorted by the first alpha unless every checked channel fits the tolerance already.
        bool oneGroup = !(byAlpha || byColor);
        if (!oneGroup) {
            const double* e0 = entry(order_[0]) + 2;
            std::copy(e0, e0 + nout, lo_.begin());
            std::copy(e0, e0 + nout, hi_.begin());
            for (int s : order_) {
                const double* e = entry(s) + 2;
                for (int c = 0; c < nout; ++c) {
                    lo_[c] = std::min(lo_[c], e[c]);
                    hi_[c] = std::max(hi_[c], e[c]);
                }
            }
            oneGroup = true;
            for (int c = 0; c < nout && oneGroup; ++c)
                if (c < na ? byAlpha : byColor)
                    oneGroup = hi_[c] - lo_[c] <=
                               (c < na ? *options.alphaTolerance : *options.colorTolerance);
        }
        if (!oneGroup) {
            sortable_.clear();
            for (int s : order_) sortable_.emplace_back(entry(s)[2], s);
            std::sort(sortable_.begin(), sortable_.end());
            for (std::size_t t = 0; t < order_.size(); ++t) order_[t] = sortable_[t].second;
        }
        meter.add(order_.size() * std::size_t(nout + 1));
        std::size_t p = 0;
        while (p < order_.size()) {
            const double* e0 = entry(order_[p]);
            std::copy(e0 + 2, e0 + 2 + nout, lo_.begin());
            std::copy(e0 + 2, e0 + 2 + nout, hi_.begin());
            std::size_t q = p + 1;
            for (; q < order_.size(); ++q) {
                const double* e = entry(order_[q]) + 2;
                bool fits = true;
                for (int c = 0; c < nout && fits; ++c) {
                    if (c < na ? !byAlpha : !byColor) continue;
                    const double tol = c < na ? *options.alphaTolerance : *options.colorTolerance;
                    fits = std::max(hi_[c], e[c]) - std::min(lo_[c], e[c]) <= tol;
                }
                if (!fits) break;
                for (int c = 0; c < nout; ++c) {
                    lo_[c] = std::min(lo_[c], e[c]);
                    hi_[c] = std::max(hi_[c], e[c]);
                }
            }
            // Subpixels order_[p, q) become one group.
            Group g{key,      std::uint32_t(j), std::uint32_t(q - p), ~0u, 0, true,
                    HUGE_VAL, -HUGE_VAL,        groupSum_.size(),     true};
            groupSum_.resize(groupSum_.size() + std::size_t(nout), 0.0);
            double* sum = &groupSum_[g.sum];
            for (std::size_t t = p; t < q; ++t) {
                const int s = order_[t];
                const double* e = entry(s);
                g.mask |= Mask(1) << s;
                g.legacy = g.legacy && ((legacy_[j] >> s) & 1u);
                g.zf = std::min(g.zf, e[0]);
                g.zb = std::max(g.zb, e[1]);
                g.first = std::min(g.first, first_[j * kSubpixelCount + std::size_t(s)]);
                for (int c = 0; c < nout; ++c) sum[c] += e[2 + c];
            }
            groups_.push_back(g);
            p = q;
        }
    }
}

void VolumeBinner::reduce(std::size_t limit, int nout, WorkMeter& meter) {
    std::size_t alive = groups_.size();
    if (alive <= limit || nout == 0) return;
    // The pixel's mean transmittance in front of each bin (bins in depth order; groups of all
    // keys count).
    const std::size_t nb = bound_.size() - 1;
    std::vector<double>& front = lo_;
    front.assign(nb + 1, 0.0);
    for (const Group& g : groups_) front[g.bin + 1] += groupSum_[g.sum] / kSubpixelCount;
    double t = 1.0;
    for (std::size_t j = 0; j <= nb; ++j) {
        const double a = std::clamp(front[j], 0.0, 1.0);
        t *= 1.0 - a;
        front[j] = t;
    }
    // Groups of one (key, bin) are consecutive and sorted by their first alpha: neighbours.
    auto mean = [&](const Group& g, int c) { return groupSum_[g.sum + std::size_t(c)] / g.count; };
    auto cost = [&](std::size_t x, std::size_t y) {
        const Group &a = groups_[x], &b = groups_[y];
        double d = 0.0;
        for (int c = 0; c < nout; ++c) d = std::max(d, std::abs(mean(a, c) - mean(b, c)));
        return d * double(a.count) * double(b.count) / double(a.count + b.count) * front[a.bin];
    };
    struct Pair {
        double cost;
        std::uint32_t x, y, cx, cy; // group indices and their counts when made
        bool operator<(const Pair& o) const {
            return cost > o.cost || (cost == o.cost && (x > o.x || (x == o.x && y > o.y)));
        }
    };
    std::vector<Pair> heap;
    std::vector<std::uint32_t> next(groups_.size()), prev(groups_.size());
    const std::uint32_t none = ~0u;
    for (std::size_t k = 0; k < groups_.size(); ++k) {
        const bool linked = k + 1 < groups_.size() && groups_[k + 1].key == groups_[k].key &&
                            groups_[k + 1].bin == groups_[k].bin;
        next[k] = linked ? std::uint32_t(k + 1) : none;
        prev[k] = k > 0 && next[k - 1] == k ? std::uint32_t(k - 1) : none;
        if (linked)
            heap.push_back({cost(k, k + 1), std::uint32_t(k), std::uint32_t(k + 1),
                            groups_[k].count, groups_[k + 1].count});
    }
    std::make_heap(heap.begin(), heap.end());
    while (alive > limit && !heap.empty()) {
        std::pop_heap(heap.begin(), heap.end());
        const Pair p = heap.back();
        heap.pop_back();
        meter.add(std::uint64_t(nout) + 8);
        Group &a = groups_[p.x], &b = groups_[p.y];
        if (!a.alive || !b.alive || next[p.x] != p.y || a.count != p.cx || b.count != p.cy)
            continue;
        // b joins a; a keeps its place (its sums are no longer sorted, but neighbours stay).
        a.count += b.count;
        a.mask |= b.mask;
        a.legacy = a.legacy && b.legacy;
        a.zf = std::min(a.zf, b.zf);
        a.zb = std::max(a.zb, b.zb);
        a.first = std::min(a.first, b.first);
        for (int c = 0; c < nout; ++c)
            groupSum_[a.sum + std::size_t(c)] += groupSum_[b.sum + std::size_t(c)];
        b.alive = false;
        --alive;
        next[p.x] = next[p.y];
        if (next[p.y] != none) prev[next[p.y]] = p.x;
        // The pairs on either side changed cost; their old entries are stale (counts differ).
        if (next[p.x] != none) {
            heap.push_back(
                {cost(p.x, next[p.x]), p.x, next[p.x], a.count, groups_[next[p.x]].count});
            std::push_heap(heap.begin(), heap.end());
        }
        if (prev[p.x] != none) {
            heap.push_back(
                {cost(prev[p.x], p.x), prev[p.x], p.x, groups_[prev[p.x]].count, a.count});
            std::push_heap(heap.begin(), heap.end());
        }
    }
}

void VolumeBinner::write(const PixelHits& hits, int na, int nv, PixelHits& out,
                         std::vector<std::uint32_t>& source) const {
    for (const Group& g : groups_) {
        if (!g.alive) continue;
        const std::uint32_t hit = cand_[g.first];
        out.mask.push_back(g.mask == kMaskFull && g.legacy ? kMaskEmpty : g.mask);
        out.zf.push_back(float(g.zf));
        out.zb.push_back(std::max(float(g.zb), float(g.zf)));
        out.flags.push_back(hits.flags[hit]);
        out.id.push_back(hits.id[hit]);
        out.normal.insert(out.normal.end(), 3, 0.0f);
        const double* sum = &groupSum_[g.sum];
        for (int c = 0; c < na; ++c)
            out.alpha.push_back(float(std::clamp(sum[c] / g.count, 0.0, 1.0)));
        for (int c = 0; c < nv; ++c) out.value.push_back(float(sum[na + c] / g.count));
        source.push_back(hit);
    }
}

std::size_t VolumeBinner::depthGroups(const PixelHits& hits, const CollapseOptions& options,
                                      int most) {
    if (!options.depthTolerance) return 1;
    const double t = *options.depthTolerance;
    auto count = [&](const std::vector<float>& z) {
        std::size_t groups = 0;
        double start = 0.0;
        for (std::size_t k = 0; k < z.size() && groups <= std::size_t(most); ++k)
            if (k == 0 || z[k] - start > (options.depthRelative ? t * std::abs(start) : t)) {
                ++groups;
                start = z[k];
            }
        return groups;
    };
    depth_.clear();
    for (std::uint32_t i : cand_) depth_.push_back(hits.zf[i]);
    if (!std::is_sorted(depth_.begin(), depth_.end())) std::sort(depth_.begin(), depth_.end());
    const std::size_t fronts = count(depth_);
    if (fronts > std::size_t(most)) return fronts;
    depth_.clear();
    for (std::uint32_t i : cand_) depth_.push_back(hits.zb[i]);
    std::sort(depth_.begin(), depth_.end());
    return std::max(fronts, count(depth_));
}

void VolumeBinner::prepare(std::size_t na, std::size_t nv) {
    const std::size_t nb = bound_.size() - 1;
    stride_ = 3 + 2 * (na + nv) + nv;
    if (acc_.size() < nb * kSubpixelCount * stride_) acc_.resize(nb * kSubpixelCount * stride_);
    if (first_.size() < nb * kSubpixelCount) first_.resize(nb * kSubpixelCount);
    if (covered_.size() < nb) {
        covered_.resize(nb);
        legacy_.resize(nb);
    }
}

bool VolumeBinner::bin(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                       const HitLayout& layout, const CollapseOptions& options, PixelHits& out,
                       std::vector<std::uint32_t>& source, WorkMeter& meter) {
    const int K = options.maxSamples;
    cand_.clear();
    for (std::uint32_t i = 0; i < hits.size(); ++i)
        if (valid[i] && candidate(hits, i, options)) cand_.push_back(i);
    // Below K = 4 there would be one bin, and the search's measured merges do better (K = 1 on
    // denseImage: 1e-6 against 9e-4).
    if (K < kBinsPerLimit ||
        cand_.size() < std::max<std::size_t>(kMinCandidates, 4 * std::size_t(K)))
        return false;
    const std::size_t na = std::size_t(layout.alphaCount), nv = std::size_t(layout.valueCount());
    // The total order with flags and id first, so that each (flags, id) is one range: by keys
    // of the leading fields, the full comparison only where they tie.
    keys_.clear();
    for (std::uint32_t i : cand_)
        keys_.push_back({hits.id[i],
                         std::uint64_t(orderedBits(hits.zf[i])) << 32 | orderedBits(hits.zb[i]),
                         hits.flags[i], i});
    std::sort(keys_.begin(), keys_.end(), [&](const SortKey& x, const SortKey& y) {
        if (x.flags != y.flags) return x.flags < y.flags;
        if (x.id != y.id) return x.id < y.id;
        if (x.depth != y.depth) return x.depth < y.depth;
        const std::uint32_t a = x.hit, b = y.hit;
        if (hits.mask[a] != hits.mask[b]) return hits.mask[a] < hits.mask[b];
        if (int c = compareFloats(&hits.alpha[a * na], &hits.alpha[b * na], na)) return c < 0;
        if (int c = compareFloats(hits.value.data() + a * nv, hits.value.data() + b * nv, nv))
            return c < 0;
        return a < b;
    });
    for (std::size_t k = 0; k < cand_.size(); ++k) cand_[k] = keys_[k].hit;
    meter.add(cand_.size());
    if (depthGroups(hits, options, K) <= std::size_t(K)) return false;
    binned_.assign(hits.size(), 0);
    for (std::uint32_t i : cand_) binned_[i] = 1;
    logT_.resize(cand_.size() * na);
    for (std::size_t k = 0; k < cand_.size(); ++k)
        for (std::size_t a = 0; a < na; ++a) {
            const double al = std::clamp(double(hits.alpha[cand_[k] * na + a]), 0.0, 1.0);
            logT_[k * na + a] = al < 1.0 ? std::log1p(-al) : -HUGE_VAL;
        }
    boundaries(hits, valid, std::max(1, K / kBinsPerLimit), meter);
    if (bound_.size() - 1 > cand_.size() / 2) return false;

    out.clear();
    source.clear();
    for (std::uint32_t i = 0; i < hits.size(); ++i) {
        if (binned_[i]) continue;
        out.mask.push_back(hits.mask[i]);
        out.zf.push_back(hits.zf[i]);
        out.zb.push_back(hits.zb[i]);
        out.flags.push_back(hits.flags[i]);
        out.id.push_back(hits.id[i]);
        out.normal.insert(out.normal.end(), &hits.normal[3 * i], &hits.normal[3 * i] + 3);
        out.alpha.insert(out.alpha.end(), &hits.alpha[i * na], &hits.alpha[i * na] + na);
        out.value.insert(out.value.end(), hits.value.data() + i * nv,
                         hits.value.data() + i * nv + nv);
        source.push_back(i);
    }
    const std::size_t kept = out.size();

    prepare(na, nv);
    groups_.clear();
    groupSum_.clear();
    std::uint32_t key = 0;
    for (std::size_t begin = 0; begin < cand_.size(); ++key) {
        std::size_t end = begin + 1;
        while (end < cand_.size() && hits.flags[cand_[end]] == hits.flags[cand_[begin]] &&
               hits.id[cand_[end]] == hits.id[cand_[begin]])
            ++end;
        if (accumulate(hits, layout, begin, end, meter)) {
            // Overlapping pieces: composited on finer sub-bins (coincident within one, front over
            // back across them), then folded back onto the bins.
            refine(meter);
            prepare(na, nv);
            accumulate(hits, layout, begin, end, meter);
            fold(layout);
        }
        group(layout, options, key, meter);
        begin = end;
    }
    if (groups_.size() >= cand_.size()) return false;
    reduce(std::size_t(std::max<long>(long(K) - long(kept), 1)), int(na + nv), meter);
    write(hits, int(na), int(nv), out, source);
    return true;
}

} // namespace deep::detail
