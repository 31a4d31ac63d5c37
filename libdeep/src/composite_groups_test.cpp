#include "composite_groups.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace deep::detail;

namespace {

constexpr std::uint64_t kFull = ~std::uint64_t(0);

// A pixel as the production frames hold it: log volumes over the whole pixel, points (hard or
// not, some mattes, a few at +inf) with partial masks, on a coarse depth grid so that fronts, backs
// and points coincide often; alpha 0 and 1 among them. Sorted by (zf, zb).
struct RandomPixel {
    std::vector<double> zf, zb, a, col;
    std::vector<std::uint8_t> kind;
    std::vector<std::uint64_t> mask;
    int nc;

    RandomPixel(std::mt19937& rng, int n, int colors = 3) : nc(colors) {
        std::uniform_real_distribution<double> u(0, 1);
        const std::uint64_t partial[] = {0x00000000FFFFFFFFull, 0xFFFFFFFF00000000ull,
                                         0x0F0F0F0F0F0F0F0Full, 0x00000000000000FFull};
        struct Row {
            double zf, zb, a;
            std::uint8_t kind;
            std::uint64_t mask;
            std::vector<double> col;
        };
        std::vector<Row> rows;
        for (int i = 0; i < n; ++i) {
            Row r{};
            r.zf = std::floor(u(rng) * 12) * 0.25;
            const bool point = u(rng) < 0.5;
            r.a = u(rng) < 0.06 ? 1.0 : u(rng) < 0.06 ? 0.0 : u(rng);
            r.kind = std::uint8_t((point && u(rng) < 0.7 ? kKindHard : 0) |
                                  (u(rng) < 0.1 ? kKindMatte : 0));
            if (point && u(rng) < 0.03) r.zf = HUGE_VAL; // a point at +inf is still composited
            r.zb = point || r.a >= 1.0 ? r.zf : r.zf + std::floor(1 + u(rng) * 10) * 0.25;
            r.mask = point && u(rng) < 0.4 ? partial[rng() % 4] : kFull;
            for (int c = 0; c < nc; ++c) r.col.push_back(r.a * u(rng) + (r.a == 0 ? 0.1 : 0));
            rows.push_back(r);
        }
        std::sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) {
            return x.zf < y.zf || (x.zf == y.zf && x.zb < y.zb);
        });
        for (const Row& r : rows) {
            zf.push_back(r.zf);
            zb.push_back(r.zb);
            a.push_back(r.a);
            kind.push_back(r.kind);
            mask.push_back(r.mask);
            col.insert(col.end(), r.col.begin(), r.col.end());
        }
    }
    SampleSet set() const { return {zf.data(), zb.data(), a.data(), col.data(), kind.data(), nc}; }

    // Groups of subpixels that every sample covers or misses, as flatten() forms them.
    std::vector<std::uint64_t> groups() const {
        std::vector<std::uint64_t> g{kFull};
        for (const std::uint64_t m : mask) {
            const std::size_t ng = g.size();
            for (std::size_t k = 0; k < ng; ++k)
                if ((g[k] & m) && (g[k] & ~m)) {
                    g.push_back(g[k] & ~m);
                    g[k] &= m;
                }
        }
        return g;
    }
};

} // namespace

// Against composite() of each group's own samples: the same values to rounding (the shared pass
// splits a group's intervals at other groups' points and sums rates per unit depth first). With
// 1 to 5 colour channels (the pass has its own loops for 1, 3 and 4).
TEST(CompositeGroups, AgreesWithTheKernelPerGroup) {
    std::mt19937 rng(21);
    int compared = 0, multi = 0;
    const int colors[] = {3, 1, 4, 2, 5};
    for (int trial = 0; trial < 3000; ++trial) {
        const int nc = colors[trial % 5];
        const RandomPixel p(rng, 1 + trial % 40, nc);
        const SampleSet set = p.set();
        const std::size_t n = p.zf.size();
        ASSERT_TRUE(groupsShareVolumes(set, p.mask.data(), n));
        const std::vector<std::uint64_t> groups = p.groups();
        const std::size_t ng = groups.size();
        std::vector<double> color(ng * std::size_t(nc));
        std::vector<CompositeResult> res(ng);
        KernelScratch ks;
        GroupScratch gs;
        compositeGroups(set, p.mask.data(), n, groups.data(), ng, color.data(), res.data(), ks, gs);
        for (std::size_t g = 0; g < ng; ++g) {
            std::vector<std::uint32_t> index;
            for (std::uint32_t j = 0; j < n; ++j)
                if (p.mask[j] & groups[g]) index.push_back(j);
            KernelScratch sc;
            std::vector<double> expect(static_cast<std::size_t>(nc));
            const CompositeResult r =
                composite(set, index.data(), index.size(), 0, expect.data(), sc);
            ASSERT_NEAR(res[g].alpha, r.alpha, 1e-12) << "trial " << trial << " group " << g;
            ASSERT_EQ(res[g].zNearest, r.zNearest) << "trial " << trial << " group " << g;
            for (std::size_t c = 0; c < std::size_t(nc); ++c)
                ASSERT_NEAR(color[g * std::size_t(nc) + c], expect[c],
                            1e-12 * std::max(1.0, std::abs(expect[c])))
                    << "trial " << trial << " group " << g << " channel " << c;
        }
        multi += ng > 1;
        ++compared;
    }
    EXPECT_GT(multi, 1000);
    EXPECT_EQ(compared, 3000);
}

// One volume of alpha 1/2 over the whole pixel, split by a half-mask point in its middle: the
// group without the point sees the volume whole (alpha 1/2, its colour), the other the front
// half of it (1 - sqrt(1/2)), the point under it, and the back half.
TEST(CompositeGroups, VolumeSplitByAPointOfOneGroup) {
    const double zf[] = {1.0, 2.0}, zb[] = {3.0, 2.0}, a[] = {0.5, 1.0};
    const double col[] = {0.5, 0.25, 0.0, 0.0, 0.0, 1.0};
    const std::uint8_t kind[] = {0, kKindHard};
    const std::uint64_t mask[] = {kFull, 0x00000000FFFFFFFFull};
    const std::uint64_t groups[] = {0x00000000FFFFFFFFull, 0xFFFFFFFF00000000ull};
    const SampleSet set{zf, zb, a, col, kind, 3};
    double color[6];
    CompositeResult res[2];
    KernelScratch ks;
    GroupScratch gs;
    ASSERT_TRUE(groupsShareVolumes(set, mask, 2));
    compositeGroups(set, mask, 2, groups, 2, color, res, ks, gs);
    const double front = 1.0 - std::sqrt(0.5);
    EXPECT_NEAR(res[0].alpha, 1.0, 1e-15);
    EXPECT_NEAR(color[0], 0.5 * front / 0.5, 1e-15);
    EXPECT_NEAR(color[1], 0.25 * front / 0.5, 1e-15);
    EXPECT_NEAR(color[2], 1.0 - front, 1e-15); // the opaque point behind the front half
    EXPECT_NEAR(res[1].alpha, 0.5, 1e-15);
    EXPECT_NEAR(color[3], 0.5, 1e-15);
    EXPECT_NEAR(color[4], 0.25, 1e-15);
    EXPECT_EQ(color[5], 0.0);
    EXPECT_EQ(res[0].zNearest, 1.0);
    EXPECT_EQ(res[1].zNearest, 1.0);
}

// Thick hard surfaces and volumes with partial masks are not taken.
TEST(CompositeGroups, TakesOnlyVolumesOverTheWholePixel) {
    const double zf[] = {1.0, 2.0}, zb[] = {2.0, 2.0}, a[] = {0.5, 0.5}, col[6] = {};
    const std::uint8_t log[] = {0, kKindHard}, hard[] = {kKindHard, kKindHard};
    const std::uint64_t full[] = {kFull, 0xFFull}, half[] = {0xFFull, kFull};
    EXPECT_TRUE(groupsShareVolumes({zf, zb, a, col, log, 3}, full, 2));
    EXPECT_FALSE(groupsShareVolumes({zf, zb, a, col, hard, 3}, full, 2));
    EXPECT_FALSE(groupsShareVolumes({zf, zb, a, col, log, 3}, half, 2));
}
