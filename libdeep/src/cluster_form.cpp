// Forming clusters: one sweep over the hits in the total order (increasing Z first). A hit joins
// the first open cluster it agrees with on every key and that it does not break the layering
// rule of; else it opens a cluster. Clusters close for good once the depth key makes them
// unreachable (hits only get deeper).
#include "cluster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace deep::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Whether two depth ranges interact in the kernel: they overlap, one point lies strictly inside
// the other, or they coincide. Touching ranges composite in order ("over") and do not.
bool interacts(float lo1, float hi1, float lo2, float hi2) {
    return !(hi1 <= lo2 || hi2 <= lo1) || (lo1 == lo2 && hi1 == hi2);
}

int lowestBit(Mask m) {
    return __builtin_ctzll(m);
}

} // namespace

void ClusterFormer::form(const OrderedHits& hits, const CollapseOptions& o, ClusterList& out,
                         WorkMeter& meter) {
    const std::size_t n = hits.size();
    mask_.clear();
    lo_.clear();
    hi_.clear();
    zbMin_.clear();
    anchor_.clear();
    joined_.clear();
    tol_.clear();
    keyFlags_.clear();
    keyId_.clear();
    open_.clear();
    subLo_.clear();
    subHi_.clear();
    subCount_.clear();
    assign_.resize(n);

    const bool depthKey = o.depthTolerance.has_value();
    const double depthTol = depthKey ? std::max(0.0, double(*o.depthTolerance)) : 0.0;
    auto tolerance = [&](std::size_t k) {
        return o.depthRelative ? depthTol * std::fabs(double(lo_[k])) : depthTol;
    };
    const bool normalKey = o.normalTolerance.has_value();
    const bool exactNormal = normalKey && *o.normalTolerance <= 0.0f;
    const double cosTol = normalKey ? std::cos(double(*o.normalTolerance) * M_PI / 180.0) : 1.0;

    auto sameNormal = [&](std::uint32_t a, std::uint32_t p) {
        const float* na = &hits.normal[3 * std::size_t(a)];
        const float* np = &hits.normal[3 * std::size_t(p)];
        const bool ha = na[0] != 0 || na[1] != 0 || na[2] != 0,
                   hp = np[0] != 0 || np[1] != 0 || np[2] != 0;
        if (!ha || !hp) return ha == hp;
        if (exactNormal) return na[0] == np[0] && na[1] == np[1] && na[2] == np[2];
        return double(na[0]) * np[0] + double(na[1]) * np[1] + double(na[2]) * np[2] >= cosTol;
    };
    // The work of one hit, counted here and handed to the meter when the hit is placed (the
    // meter only ever adds, so it throws for the same pixels).
    std::uint64_t steps = 0;
    auto sub = [&](std::vector<float>& v, std::size_t k, int s) -> float& {
        return v[k * kSubpixelCount + std::size_t(s)];
    };

    // Hits of one cluster that meet in a subpixel are combined there into one sample. That is
    // exact for coincident log samples and points, but not for overlapping thick hard surfaces
    // (a product of linear ramps is no ramp) nor for opaque ones (the kernel shares coincident
    // opaque samples equally, which does not survive combining some of them first): refused.
    const std::size_t na = n ? hits.alpha.size() / n : 0; // alphas a hit
    auto opaque = [&](std::uint32_t p) {
        for (std::size_t a = 0; a < na; ++a)
            if (hits.alpha[p * na + a] >= 1.0f) return true;
        return false;
    };
    auto badMeeting = [&](std::size_t k, std::uint32_t p, bool pOpaque) {
        const float zf = hits.zf[p], zb = hits.zb[p];
        const bool hard = isHardSurface(hits.flags[p]);
        steps += std::uint64_t(bitCount(hits.mask[p] & mask_[k]));
        for (Mask b = hits.mask[p] & mask_[k]; b; b &= b - 1) {
            const int s = lowestBit(b);
            const float lo = sub(subLo_, k, s), hi = sub(subHi_, k, s);
            if (!interacts(lo, hi, zf, zb)) continue;
            if (pOpaque || ((opaque_[k] >> s) & 1u) || (hard && (zb > zf || hi > lo))) return true;
        }
        return false;
    };
    // The clusters' neighbour sets: built once a pixel has kNeighboursFrom clusters (with fewer
    // the plain pass is as cheap), kept while it has at most kNeighbourClusters, and not used
    // where most clusters share subpixels (a fog bin's cover all 64: they would skip little).
    bool sets = false, built = false;
    ClusterSet coverP{}; // the clusters covering a subpixel of the current hit
    auto buildSets = [&] {
        built = true;
        const std::size_t nc = mask_.size();
        cover_.fill(ClusterSet{});
        for (std::size_t d = 0; d < nc; ++d)
            for (Mask b = mask_[d]; b; b &= b - 1)
                cover_[std::size_t(lowestBit(b))][d / 64] |= 1ull << d % 64;
        neighbours_.assign(nc, ClusterSet{});
        std::size_t degrees = 0;
        for (std::size_t d = 0; d < nc; ++d) {
            for (Mask b = mask_[d]; b; b &= b - 1)
                for (std::size_t w = 0; w < kNeighbourWords; ++w)
                    neighbours_[d][w] |= cover_[std::size_t(lowestBit(b))][w];
            for (std::size_t w = 0; w < kNeighbourWords; ++w)
                degrees += std::size_t(bitCount(neighbours_[d][w]));
        }
        sets = 4 * degrees <= 3 * nc * nc;
    };
    // The layering rule: with p in cluster k, k's range meets another cluster's range in a
    // subpixel they share exactly when their hits there meet.
    // A pair of clusters of which one took a hit since both exist passed this check then, and
    // every change since was a join that passed it again: while their ranges' meeting stays as
    // it was, only the subpixels of p can break it.
    auto layered = [&](std::size_t k, std::uint32_t p) {
        const float zf = hits.zf[p], zb = hits.zb[p];
        const Mask m = hits.mask[p], newMask = mask_[k] | m;
        const float newLo = std::min(lo_[k], zf), newHi = std::max(hi_[k], zb);
        steps += mask_.size();
        // The clusters sharing a subpixel with k or p, in index order (the meter's order).
        ClusterSet near{};
        if (sets)
            for (std::size_t w = 0; w < kNeighbourWords; ++w)
                near[w] = (neighbours_[k][w] | coverP[w]) & ~(k / 64 == w ? 1ull << k % 64 : 0);
        std::size_t w = 0;
        Mask bits = near[0];
        for (std::size_t d = sets ? 0 : std::size_t(-1);;) {
            if (sets) {
                while (!bits && ++w < kNeighbourWords) bits = near[w];
                if (!bits) break;
                d = 64 * w + std::size_t(lowestBit(bits));
                bits &= bits - 1;
            } else {
                if (++d == mask_.size()) break;
                if (d == k) continue;
            }
            const Mask shared = mask_[d] & newMask;
            if (!shared || hi_[d] < newLo || lo_[d] > newHi) continue;
            steps += std::uint64_t(bitCount(shared));
            const bool meet = interacts(newLo, newHi, lo_[d], hi_[d]);
            const bool checked = std::max(joined_[k], joined_[d]) > anchor_[std::max(k, d)];
            const Mask check =
                checked && interacts(lo_[k], hi_[k], lo_[d], hi_[d]) == meet ? shared & m : shared;
            for (Mask b = check; b; b &= b - 1) {
                const int s = lowestBit(b);
                float lo = sub(subLo_, k, s), hi = sub(subHi_, k, s);
                if ((m >> s) & 1u) {
                    lo = std::min(lo, zf);
                    hi = std::max(hi, zb);
                }
                if (interacts(lo, hi, sub(subLo_, d, s), sub(subHi_, d, s)) != meet) return false;
                // Meeting is only honest between single hits (a point inside a volume): with
                // two hits of one cluster there, the other's hit may lie between them.
                const int count =
                    subCount_[k * kSubpixelCount + std::size_t(s)] + int((m >> s) & 1u);
                if (meet && (count != 1 || subCount_[d * kSubpixelCount + std::size_t(s)] != 1))
                    return false;
            }
        }
        return true;
    };

    opaque_.clear();
    for (std::uint32_t p = 0; p < n; ++p) {
        const float zf = hits.zf[p], zb = hits.zb[p];
        const Flags f = hits.flags[p];
        const bool pOpaque = opaque(p);
        coverP = ClusterSet{};
        if (sets)
            for (Mask b = hits.mask[p]; b; b &= b - 1)
                for (std::size_t w = 0; w < kNeighbourWords; ++w)
                    coverP[w] |= cover_[std::size_t(lowestBit(b))][w];
        steps += 1 + open_.size();
        if (depthKey) {
            std::size_t w = 0;
            for (std::uint32_t k : open_)
                if (double(zf) - double(lo_[k]) <= tol_[k]) open_[w++] = k;
            open_.resize(w);
        }
        // (Every open cluster is now within the tolerance of its nearest depth.)
        std::size_t chosen = mask_.size();
        const std::uint64_t pId = o.byId ? hits.id[p] : 0;
        for (std::uint32_t k : open_) {
            if (keyFlags_[k] != f) continue;
            if (o.byId && keyId_[k] != pId) continue;
            if (depthKey &&
                double(std::max(hi_[k], zb)) - double(std::min(zbMin_[k], zb)) > tol_[k])
                continue;
            if (normalKey && !sameNormal(anchor_[k], p)) continue;
            if (badMeeting(k, p, pOpaque)) continue;
            if (!layered(k, p)) continue;
            chosen = k;
            break;
        }
        if (chosen == mask_.size()) {
            mask_.push_back(0);
            opaque_.push_back(0);
            lo_.push_back(zf);
            hi_.push_back(zb);
            zbMin_.push_back(zb);
            anchor_.push_back(p);
            joined_.push_back(p);
            tol_.push_back(0.0);
            keyFlags_.push_back(f);
            keyId_.push_back(pId);
            subLo_.resize(subLo_.size() + kSubpixelCount, kInf);
            subHi_.resize(subHi_.size() + kSubpixelCount, -kInf);
            subCount_.resize(subCount_.size() + kSubpixelCount, 0);
            open_.push_back(std::uint32_t(chosen));
            if (!built && mask_.size() == kNeighboursFrom) buildSets();
        }
        const std::size_t k = chosen;
        if (sets && k >= kNeighbourClusters) sets = false;
        if (sets) {
            if (k == neighbours_.size()) neighbours_.emplace_back();
            // The clusters on k's new subpixels become its neighbours, and it theirs.
            ClusterSet met{};
            for (Mask b = hits.mask[p] & ~mask_[k]; b; b &= b - 1) {
                ClusterSet& c = cover_[std::size_t(lowestBit(b))];
                for (std::size_t w = 0; w < kNeighbourWords; ++w) met[w] |= c[w];
                c[k / 64] |= 1ull << k % 64;
            }
            for (std::size_t w = 0; w < kNeighbourWords; ++w) {
                neighbours_[k][w] |= met[w];
                for (Mask j = met[w]; j; j &= j - 1)
                    neighbours_[64 * w + std::size_t(lowestBit(j))][k / 64] |= 1ull << k % 64;
            }
        }
        mask_[k] |= hits.mask[p];
        if (pOpaque) opaque_[k] |= hits.mask[p];
        lo_[k] = std::min(lo_[k], zf);
        if (depthKey) tol_[k] = tolerance(k);
        hi_[k] = std::max(hi_[k], zb);
        zbMin_[k] = std::min(zbMin_[k], zb);
        for (Mask b = hits.mask[p]; b; b &= b - 1) {
            const int s = lowestBit(b);
            sub(subLo_, k, s) = std::min(sub(subLo_, k, s), zf);
            sub(subHi_, k, s) = std::max(sub(subHi_, k, s), zb);
            std::uint8_t& c = subCount_[k * kSubpixelCount + std::size_t(s)];
            c = std::uint8_t(std::min(255, c + 1));
        }
        joined_[k] = p;
        assign_[p] = std::uint32_t(k);
        meter.add(steps);
        steps = 0;
    }

    // Member lists, grouped by cluster, in position order.
    const std::size_t nc = mask_.size();
    out.clear();
    count_.assign(nc + 1, 0);
    for (std::uint32_t p = 0; p < n; ++p) ++count_[assign_[p] + 1];
    std::partial_sum(count_.begin(), count_.end(), count_.begin());
    out.clusters.resize(nc);
    for (std::size_t k = 0; k < nc; ++k)
        out.clusters[k] = {count_[k], count_[k + 1] - count_[k], hits.flags[anchor_[k]]};
    out.pool.resize(n);
    for (std::uint32_t p = 0; p < n; ++p) out.pool[count_[assign_[p]]++] = {p, hits.mask[p]};
}

std::uint64_t ClusterFormer::enforceLayering(const OrderedHits& hits, ClusterList& clusters,
                                             WorkMeter& meter) {
    std::uint64_t splits = 0;
    for (;;) {
        const std::size_t nc = clusters.clusters.size();
        meter.add(clusters.pool.size() + nc);
        mask_.assign(nc, 0);
        lo_.assign(nc, kInf);
        hi_.assign(nc, -kInf);
        for (std::size_t c = 0; c < nc; ++c) {
            const Member* m = clusters.members(c);
            for (std::uint32_t k = 0; k < clusters.clusters[c].count; ++k) {
                mask_[c] |= m[k].mask;
                lo_[c] = std::min(lo_[c], hits.zf[m[k].position]);
                hi_[c] = std::max(hi_[c], hits.zb[m[k].position]);
            }
        }
        // Subpixel ranges only for clusters that take part in a pair needing the check.
        subLo_.assign(nc * kSubpixelCount, kInf);
        subHi_.assign(nc * kSubpixelCount, -kInf);
        subCount_.assign(nc * kSubpixelCount, 0);
        split_.assign(nc, 0);
        std::vector<std::uint8_t>& filled = split_; // bit 1: ranges filled, bit 2: to split
        auto fill = [&](std::size_t c) {
            if (filled[c] & 1u) return;
            filled[c] |= 1u;
            const Member* m = clusters.members(c);
            for (std::uint32_t k = 0; k < clusters.clusters[c].count; ++k)
                for (Mask b = m[k].mask; b; b &= b - 1) {
                    const std::size_t i = c * kSubpixelCount + std::size_t(lowestBit(b));
                    subLo_[i] = std::min(subLo_[i], hits.zf[m[k].position]);
                    subHi_[i] = std::max(subHi_[i], hits.zb[m[k].position]);
                    subCount_[i] = std::uint8_t(std::min(255, subCount_[i] + 1));
                }
        };
        order_.resize(nc);
        std::iota(order_.begin(), order_.end(), 0u);
        std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
            return lo_[a] < lo_[b] || (lo_[a] == lo_[b] && a < b);
        });
        bool any = false;
        for (std::size_t ii = 0; ii < nc; ++ii) {
            const std::uint32_t i = order_[ii];
            for (std::size_t jj = ii + 1; jj < nc && lo_[order_[jj]] <= hi_[i]; ++jj) {
                const std::uint32_t j = order_[jj];
                const Mask shared = mask_[i] & mask_[j];
                meter.add(1);
                if (!shared) continue;
                if (clusters.clusters[i].count < 2 && clusters.clusters[j].count < 2) continue;
                fill(i);
                fill(j);
                meter.add(std::uint64_t(bitCount(shared)));
                const bool meet = interacts(lo_[i], hi_[i], lo_[j], hi_[j]);
                for (Mask b = shared; b; b &= b - 1) {
                    const std::size_t s = std::size_t(lowestBit(b));
                    if (interacts(subLo_[i * kSubpixelCount + s], subHi_[i * kSubpixelCount + s],
                                  subLo_[j * kSubpixelCount + s],
                                  subHi_[j * kSubpixelCount + s]) != meet) {
                        for (std::uint32_t c : {i, j})
                            if (clusters.clusters[c].count > 1) {
                                filled[c] |= 2u;
                                any = true;
                            }
                        break;
                    }
                }
            }
        }
        if (!any) return splits;
        copy_ = clusters;
        clusters.clear();
        for (std::size_t c = 0; c < nc; ++c) {
            const ClusterList::Entry& e = copy_.clusters[c];
            const Member* m = copy_.members(c);
            if (filled[c] & 2u) {
                ++splits;
                for (std::uint32_t k = 0; k < e.count; ++k) {
                    clusters.clusters.push_back({std::uint32_t(clusters.pool.size()), 1, e.flags});
                    clusters.pool.push_back(m[k]);
                }
            } else {
                clusters.clusters.push_back(
                    {std::uint32_t(clusters.pool.size()), e.count, e.flags});
                clusters.pool.insert(clusters.pool.end(), m, m + e.count);
            }
        }
    }
}

} // namespace deep::detail
