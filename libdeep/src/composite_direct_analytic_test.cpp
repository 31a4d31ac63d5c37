#include "composite_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace deep::detail;

namespace {

// Random samples of one subpixel on a coarse depth grid (so fronts and backs coincide often):
// volumes, hard surfaces thick and thin, mattes, alpha 0 and 1; sorted by (zf, zb).
struct RandomSet {
    std::vector<double> zf, zb, a, col;
    std::vector<std::uint8_t> kind;
    int nc = 3;

    RandomSet(std::mt19937& rng, int n) {
        std::uniform_real_distribution<double> u(0, 1);
        for (int i = 0; i < n; ++i) {
            const double f = std::floor(u(rng) * 12) * 0.25;
            const double b = u(rng) < 0.35 ? f : f + std::floor(1 + u(rng) * 10) * 0.25;
            const double alpha = u(rng) < 0.08 ? 1.0 : u(rng) < 0.08 ? 0.0 : u(rng);
            std::uint8_t k =
                std::uint8_t((u(rng) < 0.4 ? kKindHard : 0) | (u(rng) < 0.1 ? kKindMatte : 0));
            zf.push_back(f);
            zb.push_back(!(k & kKindHard) && alpha >= 1.0 ? f : b);
            a.push_back(alpha);
            kind.push_back(k);
            for (int c = 0; c < nc; ++c) col.push_back(alpha * u(rng) + (alpha == 0 ? 0.1 : 0));
        }
        std::vector<std::uint32_t> order(static_cast<std::size_t>(n));
        std::iota(order.begin(), order.end(), 0u);
        std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
            return zf[x] < zf[y] || (zf[x] == zf[y] && zb[x] < zb[y]);
        });
        RandomSet sorted = *this;
        for (std::size_t j = 0; j < order.size(); ++j) {
            sorted.zf[j] = zf[order[j]];
            sorted.zb[j] = zb[order[j]];
            sorted.a[j] = a[order[j]];
            sorted.kind[j] = kind[order[j]];
            for (int c = 0; c < nc; ++c)
                sorted.col[j * std::size_t(nc) + std::size_t(c)] =
                    col[order[j] * std::size_t(nc) + std::size_t(c)];
        }
        *this = sorted;
    }
    SampleSet set() const { return {zf.data(), zb.data(), a.data(), col.data(), kind.data(), nc}; }
};

bool disjoint(const SampleSet& set, const std::vector<std::uint32_t>& index) {
    for (std::size_t k = 1; k < index.size(); ++k) {
        const std::uint32_t i = index[k], p = index[k - 1];
        if (set.zf[i] < set.zb[p] || (set.zf[i] == set.zf[p] && set.zb[i] == set.zb[p]))
            return false;
    }
    return true;
}

} // namespace

// compositeDirect() with per-sample shares still runs the general loop it always ran; without
// them it takes compositeDirectAnalytic(). The colour and alpha must be the same bits.
TEST(CompositeDirectAnalytic, SameBitsAsTheGeneralLoop) {
    std::mt19937 rng(11);
    int compared = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        const RandomSet s(rng, 2 + trial % 23);
        const SampleSet set = s.set();
        std::vector<std::uint32_t> index(s.zf.size());
        std::iota(index.begin(), index.end(), 0u);
        if (disjoint(set, index)) continue;
        const std::size_t n = index.size();
        KernelScratch a, b;
        std::vector<double> ca(n), cc(n * 3);
        SampleContributions shares{ca.data(), cc.data()};
        double fast[3], general[3];
        const CompositeResult rf = compositeDirect(set, index.data(), n, 0, fast, a);
        const CompositeResult rg = compositeDirect(set, index.data(), n, 0, general, b, &shares);
        ASSERT_EQ(rf.alpha, rg.alpha) << "trial " << trial;
        ASSERT_EQ(rf.zNearest, rg.zNearest) << "trial " << trial;
        for (int c = 0; c < 3; ++c) ASSERT_EQ(fast[c], general[c]) << "trial " << trial;
        ASSERT_EQ(a.steps, b.steps) << "trial " << trial;
        ++compared;
    }
    EXPECT_GT(compared, 2500);
}

// Two subpixel groups of one pixel: both hold the samples in front of the first sample that
// only one of them holds. Resuming each from the shared prefix gives the bits (and the work
// count) of running it from the start.
TEST(CompositeDirectAnalytic, GroupsResumedFromTheSharedPrefixKeepTheirBits) {
    std::mt19937 rng(12);
    int resumed = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        const RandomSet s(rng, 3 + trial % 21);
        const SampleSet set = s.set();
        const std::size_t n = s.zf.size();
        // Sample `first` and a random half of the later ones belong to group A only.
        const std::size_t first = 1 + std::size_t(trial) % (n - 1);
        std::vector<std::uint32_t> groupA, groupB, shared(first);
        std::iota(shared.begin(), shared.end(), 0u);
        for (std::uint32_t j = 0; j < n; ++j) {
            const bool onlyA = j == first || (j > first && (rng() & 1));
            groupA.push_back(j);
            if (!onlyA) groupB.push_back(j);
        }
        KernelScratch sc;
        DirectPrefix prefix;
        directAnalyticPrefix(set, shared.data(), shared.size(), s.zf[first], sc, prefix);
        if (!prefix.valid) continue;
        for (const auto* group : {&groupA, &groupB}) {
            if (group->empty() || disjoint(set, *group)) continue;
            KernelScratch whole, part;
            double fromStart[3], fromPrefix[3];
            const CompositeResult r0 =
                compositeDirectAnalytic(set, group->data(), group->size(), fromStart, whole);
            CompositeResult r1;
            ASSERT_TRUE(directAnalyticResume(set, group->data(), group->size(), prefix, fromPrefix,
                                             part, r1))
                << "trial " << trial;
            ASSERT_EQ(r0.alpha, r1.alpha) << "trial " << trial;
            ASSERT_EQ(r0.zNearest, r1.zNearest) << "trial " << trial;
            for (int c = 0; c < 3; ++c) ASSERT_EQ(fromStart[c], fromPrefix[c]) << "trial " << trial;
            ASSERT_EQ(whole.steps, part.steps) << "trial " << trial;
            ++resumed;
        }
    }
    EXPECT_GT(resumed, 2000);
}

// A resume whose group does not continue the prefix's depths is refused, not miscomputed.
TEST(CompositeDirectAnalytic, ResumeRefusesAGroupThatDoesNotContinueThePrefix) {
    const std::vector<double> zf{1.0, 2.0, 2.5}, zb{3.0, 4.0, 2.5}, a{0.5, 0.5, 0.5};
    const std::vector<double> col{0.1, 0.2, 0.3, 0.1, 0.2, 0.3, 0.1, 0.2, 0.3};
    const std::vector<std::uint8_t> kind{0, 0, 0};
    const SampleSet set{zf.data(), zb.data(), a.data(), col.data(), kind.data(), 3};
    const std::vector<std::uint32_t> shared{0, 1}, other{2};
    KernelScratch sc;
    DirectPrefix prefix;
    directAnalyticPrefix(set, shared.data(), shared.size(), 2.5, sc, prefix);
    ASSERT_TRUE(prefix.valid);
    EXPECT_EQ(prefix.z, 2.0);
    double color[3];
    CompositeResult r;
    EXPECT_FALSE(directAnalyticResume(set, other.data(), other.size(), prefix, color, sc, r));
}
