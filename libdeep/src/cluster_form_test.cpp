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

// One cluster per member list, in opening order (absolute depth tolerance, no other keys).
std::vector<std::vector<std::uint32_t>> reference(const OrderedHits& h, float tol) {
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
    for (std::uint32_t p = 0; p < h.size(); ++p) {
        const float zf = h.zf[p], zb = h.zb[p];
        open.erase(std::remove_if(open.begin(), open.end(),
                                  [&](std::size_t k) { return double(zf) - double(lo(k)) > tol; }),
                   open.end());
        std::size_t chosen = cl.size();
        for (std::size_t k : open) {
            if (h.flags[cl[k].front()] != h.flags[p]) continue;
            if (double(std::max(hi(k), zb)) - double(std::min(zbMin(k), zb)) > tol) continue;
            bool ok = true;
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
            for (std::size_t d = 0; d < cl.size() && ok; ++d) {
                if (d == k) continue;
                const Mask shared = maskOf(d) & newMask;
                if (!shared || hi(d) < newLo || lo(d) > newHi) continue;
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
    return cl;
}

// Hits on few subpixels and close depths, so that clusters share subpixels and meet often:
// points, thin and thick volumes and surfaces, some opaque, in the total order (by Z).
OrderedHits randomHits(std::mt19937& rng, int n) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> zf(n);
    for (float& z : zf) z = std::round(u(rng) * 40.0f) / 10.0f;
    std::sort(zf.begin(), zf.end());
    OrderedHits h;
    for (int i = 0; i < n; ++i) {
        h.hit.push_back(std::uint32_t(i));
        h.mask.push_back((Mask(rng()) & 0x3f) | (Mask(1) << (rng() % 6)));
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
        const auto want = reference(h, tol);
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
