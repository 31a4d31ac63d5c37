#include "composite_kernel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

using namespace deep::detail;

TEST(ExpMoments, MatchQuadratureAcrossRates) {
    for (double s : {0.0, 1e-12, 1e-3, 0.5, 2.0, 7.0, 13.9, 14.1, 40.0, 700.0}) {
        double I[14];
        expMoments(s, 13, I);
        for (int k = 0; k <= 13; ++k) {
            // Simpson's rule on a fine grid as the independent reference.
            const int n = 20000;
            double sum = 0.0;
            for (int i = 0; i <= n; ++i) {
                const double t = double(i) / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
                sum += w * std::pow(t, k) * std::exp(-s * t);
            }
            const double ref = sum / (3.0 * n);
            EXPECT_NEAR(I[k], ref, 1e-10 * std::max(1.0, ref)) << "s=" << s << " k=" << k;
            EXPECT_GE(I[k], 0.0);
        }
    }
}

TEST(CompositeKernel, ContributionsSumToTheResult) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 1 + trial % 9, nc = 2;
        std::vector<double> zf(n), zb(n), a(n), col(std::size_t(n * nc));
        std::vector<std::uint8_t> kind(n);
        for (int i = 0; i < n; ++i) {
            zf[i] = std::floor(u(rng) * 5) * 0.5;
            zb[i] = zf[i] + (u(rng) < 0.4 ? 0.0 : std::floor(u(rng) * 4) * 0.5);
            a[i] = u(rng) < 0.1 ? 1.0 : u(rng);
            if (!(kind[i] & kKindHard) && a[i] >= 1.0) zb[i] = zf[i];
            kind[i] = std::uint8_t((u(rng) < 0.4 ? kKindHard : 0) | (u(rng) < 0.15 ? kKindMatte : 0));
            if (!(kind[i] & kKindHard) && a[i] >= 1.0) zb[i] = zf[i];
            col[std::size_t(i * nc)] = a[i] * u(rng);
            col[std::size_t(i * nc + 1)] = a[i] * u(rng);
        }
        std::vector<std::uint32_t> index(n);
        std::iota(index.begin(), index.end(), 0u);
        std::sort(index.begin(), index.end(), [&](std::uint32_t x, std::uint32_t y) {
            return zf[x] < zf[y] || (zf[x] == zf[y] && zb[x] < zb[y]);
        });
        SampleSet set{zf.data(), zb.data(), a.data(), col.data(), kind.data(), nc};
        KernelScratch scratch;
        for (int steps : {0, 3}) {
            double out[2];
            std::vector<double> ca(n), cc(std::size_t(n * nc));
            SampleContributions contrib{ca.data(), cc.data()};
            const CompositeResult r = composite(set, index.data(), index.size(), steps, out, scratch, &contrib);
            double sa = 0, s0 = 0, s1 = 0;
            for (int k = 0; k < n; ++k) {
                sa += ca[k];
                s0 += cc[std::size_t(k * nc)];
                s1 += cc[std::size_t(k * nc + 1)];
                if (kind[index[k]] & kKindMatte) EXPECT_EQ(ca[k], 0.0);
            }
            EXPECT_NEAR(sa, r.alpha, 1e-12);
            EXPECT_NEAR(s0, out[0], 1e-12);
            EXPECT_NEAR(s1, out[1], 1e-12);
            EXPECT_GE(r.alpha, -1e-15);
            EXPECT_LE(r.alpha, 1.0 + 1e-12);
        }
    }
}
