// ClusterFormer::form against the rule it implements, checked in full at every join: the same
// clusters from a plain reference that works each cluster's subpixel ranges out of its members
// and compares every pair in every shared subpixel.
#include "cluster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace deep;
using namespace deep::detail;

namespace {

bool interacts(float lo1, float hi1, float lo2, float hi2) {
    return !(hi1 <= lo2 || hi2 <= lo1) || (lo1 == lo2 && hi1 == hi2);
}

struct Range {
    float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    int count = 0;
    bool opaque = false;
};

// The subpixel range of the members of `c` (plus position `extra` if given) in subpixel s.
Range subRange(const OrderedHits& h, const std::vector<std::uint32_t>& c, int s,
               std::int64_t extra = -1) {
    Range r;
    auto take = [&](std::uint32_t p) {
        if (!((h.mask[p] >> s) & 1u)) return;
        r.lo = std::min(r.lo, h.zf[p]);
        r.hi = std::max(r.hi, h.zb[p]);
        ++r.count;
        r.opaque = r.opaque || h.alpha[p] >= 1.0f;
    };
    for (std::uint32_t p : c) take(p);
    if (extra >= 0) take(std::uint32_t(extra));
    return r;
}

// One cluster per member list, in opening order (the depth tolerance absolute, or `relative` to
// a cluster's nearest depth; the id a key with `byId`; no other keys).
// `steps`: the work the former's meter counts for the same sweep.
std::vector<std::vector<std::uint32_t>> reference(const OrderedHits& h, float tol,
                                                  std::uint64_t* steps = nullptr,
                                                  bool relative = false, bool byId = false) {
    std::uint64_t work = 0;
    std::vector<std::vector<std::uint32_t>> cl;
    std::vector<std::size_t> open;
    auto lo = [&](std::size_t k) { return h.zf[cl[k].front()]; };
    auto hi = [&](std::size_t k) {
        float v = -std::numeric_limits<float>::infinity();
        for (std::uint32_t q : cl[k]) v = std::max(v, h.zb[q]);
        return v;
    };
    auto zbMin = [&](std::size_t k) {
        float v = std::numeric_limits<float>::infinity();
        for (std::uint32_t q : cl[k]) v = std::min(v, h.zb[q]);
        return v;
    };
    auto maskOf = [&](std::size_t k) {
        Mask m = 0;
        for (std::uint32_t q : cl[k]) m |= h.mask[q];
        return m;
    };
    auto reach = [&](std::size_t k) {
        return relative ? double(tol) * std::fabs(double(lo(k))) : double(tol);
    };
    for (std::uint32_t p = 0; p < h.size(); ++p) {
        const float zf = h.zf[p], zb = h.zb[p];
        work += 1 + open.size();
        open.erase(
            std::remove_if(open.begin(), open.end(),
                           [&](std::size_t k) { return double(zf) - double(lo(k)) > reach(k); }),
            open.end());
        std::size_t chosen = cl.size();
        for (std::size_t k : open) {
            if (h.flags[cl[k].front()] != h.flags[p]) continue;
            if (byId && h.id[cl[k].front()] != h.id[p]) continue;
            if (double(std::max(hi(k), zb)) - double(std::min(zbMin(k), zb)) > reach(k)) continue;
            bool ok = true;
            work += std::uint64_t(bitCount(h.mask[p] & maskOf(k)));
            for (int s = 0; s < 64 && ok; ++s) {
                if (!((h.mask[p] >> s) & 1u)) continue;
                const Range r = subRange(h, cl[k], s);
                if (r.count && interacts(r.lo, r.hi, zf, zb) &&
                    (h.alpha[p] >= 1.0f || r.opaque ||
                     (isHardSurface(h.flags[p]) && (zb > zf || r.hi > r.lo))))
                    ok = false;
            }
            const float newLo = std::min(lo(k), zf), newHi = std::max(hi(k), zb);
            const Mask newMask = maskOf(k) | h.mask[p];
            if (ok) work += cl.size();
            for (std::size_t d = 0; d < cl.size() && ok; ++d) {
                if (d == k) continue;
                const Mask shared = maskOf(d) & newMask;
                if (!shared || hi(d) < newLo || lo(d) > newHi) continue;
                work += std::uint64_t(bitCount(shared));
                const bool meet = interacts(newLo, newHi, lo(d), hi(d));
                for (int s = 0; s < 64 && ok; ++s) {
                    if (!((shared >> s) & 1u)) continue;
                    const Range a = subRange(h, cl[k], s, p), b = subRange(h, cl[d], s);
                    if (interacts(a.lo, a.hi, b.lo, b.hi) != meet) ok = false;
                    if (meet && (a.count != 1 || b.count != 1)) ok = false;
                }
            }
            if (ok) {
                chosen = k;
                break;
            }
        }
        if (chosen == cl.size()) {
            cl.emplace_back();
            open.push_back(chosen);
        }
        cl[chosen].push_back(p);
    }
    if (steps) *steps = work;
    return cl;
}

// Hits on few subpixels and close depths, so that clusters share subpixels and meet often:
// points, thin and thick volumes and surfaces, some opaque, in the total order (by Z).
// `depths` tenths of depth apart at most; `wide`: one to three of all 64 subpixels a hit, so that
// few clusters share subpixels.
OrderedHits randomHits(std::mt19937& rng, int n, int depths = 40, bool wide = false) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> zf(n);
    for (float& z : zf) z = std::round(u(rng) * float(depths)) / 10.0f;
    std::sort(zf.begin(), zf.end());
    OrderedHits h;
    for (int i = 0; i < n; ++i) {
        h.hit.push_back(std::uint32_t(i));
        Mask mask = (Mask(rng()) & 0x3f) | (Mask(1) << (rng() % 6));
        if (wide) {
            mask = 0;
            for (unsigned b = 0, nb = 1 + rng() % 3; b < nb; ++b) mask |= Mask(1) << (rng() % 64);
        }
        h.mask.push_back(mask);
        h.legacy.push_back(0);
        const float r = u(rng);
        const float thick = r < 0.4f ? 0.0f : std::round(u(rng) * 10.0f) / 10.0f;
        h.zf.push_back(zf[i]);
        h.zb.push_back(zf[i] + thick);
        h.flags.push_back(u(rng) < 0.5f ? kFlagHardSurface : kFlagsNone);
        h.id.push_back(kNoId);
        h.normal.insert(h.normal.end(), {0.0f, 0.0f, 0.0f});
        h.alpha.push_back(u(rng) < 0.1f ? 1.0f : 0.5f);
    }
    return h;
}

} // namespace

TEST(ClusterForm, SameClustersAsTheFullLayeringCheck) {
    std::mt19937 rng(7);
    KernelScratch scratch;
    WorkMeter meter(scratch);
    ClusterFormer former;
    ClusterList out;
    int merged = 0, clusters = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const OrderedHits h = randomHits(rng, 4 + trial % 40);
        const float tol = (trial % 4 + 1) * 0.5f;
        CollapseOptions o;
        o.depthTolerance = tol;
        meter.start(0);
        former.form(h, o, out, meter);
        std::uint64_t steps = 0;
        const auto want = reference(h, tol, &steps);
        // The clusters the layering check skips for good leave the work count as it was.
        ASSERT_EQ(meter.steps(), steps) << "trial " << trial;
        ASSERT_EQ(out.clusters.size(), want.size()) << "trial " << trial;
        for (std::size_t c = 0; c < want.size(); ++c) {
            ASSERT_EQ(out.clusters[c].count, want[c].size()) << "trial " << trial;
            const Member* m = out.members(c);
            for (std::size_t i = 0; i < want[c].size(); ++i)
                ASSERT_EQ(m[i].position, want[c][i]) << "trial " << trial << " cluster " << c;
            merged += want[c].size() > 1;
        }
        clusters += int(want.size());
    }
    // Hits join clusters often and are turned away often.
    EXPECT_GT(merged, 500);
    EXPECT_GT(clusters, 4000) << merged;
}

// The id as a key and the tolerance relative to a cluster's nearest depth: the same clusters and
// work as the reference; and the work limit refuses a pixel one step past its work, not at it.
TEST(ClusterForm, SameClustersByIdAndRelativeToleranceAndTheLimit) {
    std::mt19937 rng(17);
    KernelScratch scratch;
    WorkMeter meter(scratch);
    ClusterFormer former;
    ClusterList out;
    int splitById = 0;
    for (int trial = 0; trial < 300; ++trial) {
        OrderedHits h = randomHits(rng, 4 + trial % 60, 40, trial % 3 == 0);
        for (std::uint64_t& id : h.id) id = rng() % 3;
        const bool relative = trial % 2 == 1;
        const float tol = relative ? 0.25f * float(1 + trial % 3) : 0.5f * float(1 + trial % 4);
        CollapseOptions o;
        o.depthTolerance = tol;
        o.depthRelative = relative;
        o.byId = true;
        meter.start(0);
        former.form(h, o, out, meter);
        std::uint64_t steps = 0;
        const auto want = reference(h, tol, &steps, relative, true);
        ASSERT_EQ(meter.steps(), steps) << "trial " << trial;
        ASSERT_EQ(out.clusters.size(), want.size()) << "trial " << trial;
        for (std::size_t c = 0; c < want.size(); ++c) {
            ASSERT_EQ(out.clusters[c].count, want[c].size()) << "trial " << trial;
            for (std::size_t i = 0; i < want[c].size(); ++i)
                ASSERT_EQ(out.members(c)[i].position, want[c][i]) << "trial " << trial;
        }
        splitById += want.size() > reference(h, tol, nullptr, relative, false).size();
        meter.start(steps);
        EXPECT_NO_THROW(former.form(h, o, out, meter)) << "trial " << trial;
        meter.start(steps - 1);
        EXPECT_THROW(former.form(h, o, out, meter), StepLimitExceeded) << "trial " << trial;
    }
    // The id keeps apart hits that would otherwise cluster.
    EXPECT_GT(splitById, 100);
}

// A closed cluster (out of the depth key's reach) whose far end reaches the later hits still
// bounds them by the layering rule.
TEST(ClusterForm, ClosedClusterReachingLaterHitsRefusesAJoin) {
    OrderedHits h;
    auto add = [&](Mask mask, float zf, float zb) {
        h.hit.push_back(std::uint32_t(h.zf.size()));
        h.mask.push_back(mask);
        h.legacy.push_back(0);
        h.zf.push_back(zf);
        h.zb.push_back(zb);
        h.flags.push_back(kFlagsNone);
        h.id.push_back(kNoId);
        h.normal.insert(h.normal.end(), {0.0f, 0.0f, 0.0f});
        h.alpha.push_back(0.5f);
    };
    add(0b01, 0.0f, 3.0f); // one volume cluster over [0, 3], in subpixel 1 over [0.1, 2.9]
    add(0b10, 0.1f, 2.9f);
    add(0b10, 2.95f, 2.95f); // the volume cluster is closed from here
    add(0b01, 3.0f, 3.0f);   // with the point before, meets [0, 3]; in subpixel 0 it only touches
    add(0b01, 3.2f, 3.2f);   // past the volume's end: a cluster with the one before
    KernelScratch scratch;
    WorkMeter meter(scratch);
    meter.start(0);
    ClusterFormer former;
    ClusterList out;
    CollapseOptions o;
    o.depthTolerance = 0.5f;
    former.form(h, o, out, meter);
    ASSERT_EQ(out.clusters.size(), 3u);
    EXPECT_EQ(out.clusters[0].count, 2u);
    EXPECT_EQ(out.clusters[1].count, 1u);
    EXPECT_EQ(out.members(1)[0].position, 2u);
    ASSERT_EQ(out.clusters[2].count, 2u);
    EXPECT_EQ(out.members(2)[0].position, 3u);
    EXPECT_EQ(out.members(2)[1].position, 4u);
    std::uint64_t steps = 0;
    EXPECT_EQ(reference(h, 0.5f, &steps).size(), 3u);
    EXPECT_EQ(meter.steps(), steps);
}

// Pixels of more clusters than the former keeps neighbour sets for: the same clusters and work.
TEST(ClusterForm, SameClustersPastTheNeighbourSets) {
    std::mt19937 rng(11);
    KernelScratch scratch;
    WorkMeter meter(scratch);
    ClusterFormer former;
    ClusterList out;
    std::size_t most = 0;
    for (int trial = 0; trial < 6; ++trial) {
        const OrderedHits h = randomHits(rng, 300);
        CollapseOptions o;
        o.depthTolerance = 0.5f;
        meter.start(0);
        former.form(h, o, out, meter);
        std::uint64_t steps = 0;
        const auto want = reference(h, 0.5f, &steps);
        ASSERT_EQ(out.clusters.size(), want.size()) << "trial " << trial;
        for (std::size_t c = 0; c < want.size(); ++c) {
            ASSERT_EQ(out.clusters[c].count, want[c].size()) << "trial " << trial;
            for (std::size_t i = 0; i < want[c].size(); ++i)
                ASSERT_EQ(out.members(c)[i].position, want[c][i]) << "trial " << trial;
        }
        EXPECT_EQ(meter.steps(), steps) << "trial " << trial;
        most = std::max(most, want.size());
    }
    EXPECT_GT(most, 160u);
}

// Pixels of many clusters that share few subpixels (where the former looks only at the clusters
// sharing a subpixel with a join): the same clusters and work.
TEST(ClusterForm, SameClustersWithTheNeighbourSets) {
    std::mt19937 rng(13);
    KernelScratch scratch;
    WorkMeter meter(scratch);
    ClusterFormer former;
    ClusterList out;
    int many = 0;
    for (int trial = 0; trial < 40; ++trial) {
        const OrderedHits h = randomHits(rng, 60 + 8 * trial, 30 + 10 * trial, true);
        const float tol = (trial % 3 + 1) * 0.5f;
        CollapseOptions o;
        o.depthTolerance = tol;
        meter.start(0);
        former.form(h, o, out, meter);
        std::uint64_t steps = 0;
        const auto want = reference(h, tol, &steps);
        ASSERT_EQ(out.clusters.size(), want.size()) << "trial " << trial;
        for (std::size_t c = 0; c < want.size(); ++c) {
            ASSERT_EQ(out.clusters[c].count, want[c].size()) << "trial " << trial;
            for (std::size_t i = 0; i < want[c].size(); ++i)
                ASSERT_EQ(out.members(c)[i].position, want[c][i]) << "trial " << trial;
        }
        EXPECT_EQ(meter.steps(), steps) << "trial " << trial;
        many += want.size() >= 24;
    }
    EXPECT_GT(many, 30);
}
