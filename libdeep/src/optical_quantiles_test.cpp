// The volume bins' quantiles of optical depth (optical_quantiles.h): found from the cells' sums
// and a sweep of the cells that hold them, they are the depths of one sweep over every front and
// back in depth order, to the rounding of the sums, on analytic cases and random volumes (runs
// with gaps, coincident depths, one huge density beside small ones).
#include "optical_quantiles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

using deep::detail::OpticalQuantiles;

namespace {

struct Volumes {
    std::vector<float> zf, zb;
    std::vector<double> density;
    std::vector<std::uint32_t> index;
    double total = 0.0;
    void add(float a, float b, double tau) {
        index.push_back(std::uint32_t(zf.size()));
        zf.push_back(a);
        zb.push_back(b);
        density.push_back(tau / (double(b) - double(a)));
        total += tau;
    }
};

std::vector<double> quantiles(const Volumes& v, int bins, bool sorted) {
    OpticalQuantiles q;
    std::vector<double> out;
    if (sorted)
        q.sorted(v.zf.data(), v.zb.data(), v.index.data(), v.index.size(), v.density.data(),
                 v.total, bins, out);
    else
        q.compute(v.zf.data(), v.zb.data(), v.index.data(), v.index.size(), v.density.data(),
                  v.total, bins, out);
    return out;
}

} // namespace

TEST(OpticalQuantiles, UniformMediumIsCutEvenly) {
    // One volume over [1, 5]: the quantiles of 4 bins are 2, 3 and 4.
    Volumes v;
    v.add(1.0f, 5.0f, 2.0);
    const std::vector<double> q = quantiles(v, 4, false);
    ASSERT_EQ(q.size(), 3u);
    EXPECT_NEAR(q[0], 2.0, 1e-12);
    EXPECT_NEAR(q[1], 3.0, 1e-12);
    EXPECT_NEAR(q[2], 4.0, 1e-12);
}

TEST(OpticalQuantiles, DenseSliceTakesTheQuantilesItHolds) {
    // [0, 1] with optical depth 1, [1, 1.5] with 3 (total 4): a quarter lies at 1 (a front and a
    // back there: not a boundary), half at 1 + 1/6 and three quarters at 1 + 1/3.
    Volumes v;
    v.add(0.0f, 1.0f, 1.0);
    v.add(1.0f, 1.5f, 3.0);
    const std::vector<double> q = quantiles(v, 4, false);
    ASSERT_EQ(q.size(), 2u);
    EXPECT_NEAR(q[0], 1.0 + 1.0 / 6.0, 1e-12);
    EXPECT_NEAR(q[1], 1.0 + 2.0 / 6.0, 1e-12);
    EXPECT_EQ(quantiles(v, 4, true).size(), 2u);
}

TEST(OpticalQuantiles, CellsGiveTheSortedSweepsDepths) {
    std::mt19937_64 rng(25);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int compared = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        Volumes v;
        const int n = 1 + int(rng() % 300);
        const int kind = trial % 4;
        for (int k = 0; k < n; ++k) {
            // 0: fog along rays (consecutive segments); 1: two runs with a gap; 2: depths on a
            // coarse grid (ties); 3: one huge density among small ones.
            double a = 1.0 + 0.3 * u(rng), len = 0.2 + 0.6 * u(rng);
            if (kind == 1 && k % 2) a += 10.0;
            if (kind == 2) {
                a = 1.0 + double(rng() % 8) / 4.0;
                len = double(1 + rng() % 4) / 4.0;
            }
            const double tau = kind == 3 && k == 0 ? 1e6 : u(rng);
            if (!(float(a + len) > float(a))) continue;
            v.add(float(a), float(a + len), tau);
        }
        if (v.index.empty()) continue;
        const int bins = 2 + int(rng() % 8);
        const std::vector<double> cells = quantiles(v, bins, false);
        const std::vector<double> sweep = quantiles(v, bins, true);
        ASSERT_EQ(cells.size(), sweep.size()) << "trial " << trial;
        for (std::size_t q = 0; q < cells.size(); ++q)
            EXPECT_NEAR(cells[q], sweep[q], 1e-9 * std::abs(sweep[q])) << "trial " << trial;
        compared += int(cells.size());
    }
    EXPECT_GT(compared, 5000);
}

TEST(OpticalQuantiles, NoQuantilesWithoutOpticalDepthOrBins) {
    Volumes v;
    v.add(1.0f, 2.0f, 0.0);
    EXPECT_TRUE(quantiles(v, 4, false).empty());
    v.add(2.0f, 3.0f, 1.0);
    EXPECT_TRUE(quantiles(v, 1, false).empty());
    // Volumes at both ends of float's range: cells of 3e38, the same depths as the sweep.
    Volumes w;
    w.add(-3e38f, -2e38f, 1.0);
    w.add(2e38f, 3e38f, 1.0);
    const std::vector<double> cells = quantiles(w, 4, false), sweep = quantiles(w, 4, true);
    ASSERT_EQ(cells.size(), 2u);
    ASSERT_EQ(sweep.size(), 2u);
    EXPECT_NEAR(cells[0], -2.5e38, 1e-6 * 2.5e38); // the floats nearest 3e38 and 2e38
    EXPECT_NEAR(cells[1], 2.5e38, 1e-6 * 2.5e38);
    EXPECT_NEAR(cells[0], sweep[0], 1e-12 * 2.5e38);
    EXPECT_NEAR(cells[1], sweep[1], 1e-12 * 2.5e38);
}
