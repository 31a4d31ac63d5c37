// hardIntervalQuadrature(): the integrals of an interval with many overlapping hard surfaces, by
// Gauss-Legendre over the panels where the integrand is, against closed forms, a long-double
// reference and the direct path, at the extremes (betas near 0 and 1, rates up to 1e6).
#include "composite_kernel.h"
#include "composite_parts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace deep::detail;

namespace {

// The integral over [0, 1] of exp(-S t) prod_{j != skip} (1 - beta_j t) in long double, by
// Romberg's method on 2^13 slices of [0, min(1, 80 / (Lambda - 1))]: beyond that the integrand
// is below exp(-80) of its start (its logarithm is concave with slope -Lambda at 0, Lambda - 1
// without one factor).
long double reference(double S, const std::vector<double>& beta, int skip) {
    double lambda = S;
    for (double b : beta) lambda += b;
    const long double end = lambda - 1.0 > 80.0 ? 80.0L / (lambda - 1.0) : 1.0L;
    auto f = [&](long double t) {
        long double q = std::exp(-static_cast<long double>(S) * t);
        for (int j = 0; j < int(beta.size()); ++j)
            if (j != skip) q *= 1.0L - beta[std::size_t(j)] * t;
        return q;
    };
    constexpr int kLevels = 14;
    long double table[kLevels][kLevels];
    long double h = end;
    table[0][0] = 0.5L * h * (f(0.0L) + f(end));
    for (int k = 1; k < kLevels; ++k) {
        h *= 0.5L;
        long double sum = 0.0L;
        for (long i = 1; i < (1L << k); i += 2) sum += f(i * h);
        table[k][0] = 0.5L * table[k - 1][0] + h * sum;
        long double factor = 1.0L;
        for (int l = 1; l <= k; ++l) {
            factor *= 4.0L;
            table[k][l] = table[k][l - 1] + (table[k][l - 1] - table[k - 1][l - 1]) / (factor - 1);
        }
    }
    return table[kLevels - 1][kLevels - 1];
}

struct Integrals {
    double J0;
    std::vector<double> Jj;
    int nodes = 0;
};

Integrals quadrature(double S, const std::vector<double>& beta) {
    Integrals r;
    r.Jj.assign(beta.size(), -1.0);
    r.J0 = hardIntervalQuadrature(S, beta.data(), int(beta.size()), r.Jj.data(), &r.nodes);
    return r;
}

} // namespace

TEST(CompositeQuadrature, EqualBetasGiveTheClosedForm) {
    // prod (1 - b t)^m integrates to (1 - (1 - b)^(m+1)) / (b (m + 1)); one factor fewer, m.
    for (int m : {13, 40, 200, 1000, 5000})
        for (double b : {1e-30, 1e-9, 1e-4, 0.01, 0.3, 0.9, 1.0 - 1e-12, 1.0}) {
            const std::vector<double> beta(std::size_t(m), b);
            const Integrals q = quadrature(0.0, beta);
            auto closed = [&](int k) {
                // -expm1(k log1p(-b)) / (b k): without cancellation for tiny b
                return b == 1.0 ? 1.0 / k : -std::expm1(k * std::log1p(-b)) / (b * k);
            };
            // Each factor 1 - b t and each product rounds: up to 2 m eps of relative error
            // whatever the rule (5e-14 seen at m = 5000, b = 1), beside the rule's own error.
            const double tolerance = 1e-14 + 2.2e-16 * m;
            EXPECT_NEAR(q.J0, closed(m + 1), tolerance * closed(m + 1)) << m << " " << b;
            for (int j : {0, m / 2, m - 1})
                EXPECT_NEAR(q.Jj[std::size_t(j)], closed(m), tolerance * closed(m))
                    << m << " " << b;
            EXPECT_LE(q.nodes, 6 * 16); // at most 6 panels, whatever m
        }
}

TEST(CompositeQuadrature, MatchesTheClosedFormUpTo12Surfaces) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 400; ++trial) {
        const int m = 1 + trial % 12;
        std::vector<double> beta(static_cast<std::size_t>(m));
        for (double& b : beta) {
            const double v = u(rng);
            b = v < 0.1 ? 1.0 : v < 0.2 ? 1e-12 * u(rng) : u(rng);
        }
        const double S = trial % 5 == 0 ? 0.0 : std::pow(10.0, -3.0 + 6.0 * u(rng));
        std::vector<double> closed(static_cast<std::size_t>(m));
        const double J0 = hardIntervalIntegrals(S, beta.data(), m, closed.data());
        const Integrals q = quadrature(S, beta);
        EXPECT_NEAR(q.J0, J0, 1e-13 * J0 + 1e-300) << "trial " << trial;
        for (int j = 0; j < m; ++j)
            EXPECT_NEAR(q.Jj[std::size_t(j)], closed[std::size_t(j)],
                        1e-13 * closed[std::size_t(j)] + 1e-300)
                << "trial " << trial << " j " << j;
    }
}

TEST(CompositeQuadrature, MatchesALongDoubleReferenceForManySurfaces) {
    // Mixed betas (tiny, moderate, near 1 and exactly 1) and rates from 0 to 1e6; the truncated
    // panels must keep every integral to 1e-13 of itself.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 12; ++trial) {
        const int m = 13 + 70 * trial;
        std::vector<double> beta(static_cast<std::size_t>(m));
        for (double& b : beta) {
            const double v = u(rng);
            b = v < 0.05 ? 1.0 : v < 0.1 ? 1.0 - 1e-12 : v < 0.4 ? 1e-30 : 0.05 * u(rng);
        }
        const double S = trial % 4 == 0 ? 0.0 : std::pow(10.0, -6.0 + 12.0 * u(rng));
        const Integrals q = quadrature(S, beta);
        const long double J0 = reference(S, beta, -1);
        EXPECT_NEAR(q.J0, double(J0), 1e-13 * double(J0)) << "trial " << trial;
        for (int j : {0, m / 3, m - 1}) {
            const long double Jj = reference(S, beta, j);
            EXPECT_NEAR(q.Jj[std::size_t(j)], double(Jj), 1e-13 * double(Jj))
                << "trial " << trial << " j " << j;
        }
    }
}

TEST(CompositeQuadrature, FewPanelsWhereTheIntegrandIsSmoothOrShort) {
    // Betas summing to 1: one panel of 8 nodes (the old rule took 1 + m / 8 panels of 16); to 3,
    // one of 16.
    const std::vector<double> small(1000, 1e-3), moderate(1000, 3e-3);
    EXPECT_EQ(quadrature(0.0, small).nodes, 8);
    EXPECT_EQ(quadrature(0.0, moderate).nodes, 16);
    // A steep integrand (Lambda = 5000): 6 panels over [0, 44 / 4999], none wasted beyond.
    const std::vector<double> steep(5000, 1.0);
    const Integrals q = quadrature(0.0, steep);
    EXPECT_EQ(q.nodes, 6 * 16);
    EXPECT_NEAR(q.J0, 1.0 / 5001.0, (1e-14 + 2.2e-16 * 5000) / 5001.0); // see above
}

namespace {

struct Group {
    std::vector<double> zf, zb, a, col;
    std::vector<std::uint8_t> kind;
    std::vector<std::uint32_t> index;
    void add(double f, double b, double alpha, double c0, double c1, std::uint8_t k) {
        zf.push_back(f);
        zb.push_back(b);
        a.push_back(alpha);
        col.push_back(c0);
        col.push_back(c1);
        kind.push_back(k);
    }
    SampleSet set() {
        index.resize(zf.size());
        std::iota(index.begin(), index.end(), 0u);
        std::stable_sort(index.begin(), index.end(), [&](std::uint32_t x, std::uint32_t y) {
            return zf[x] < zf[y] || (zf[x] == zf[y] && zb[x] < zb[y]);
        });
        return {zf.data(), zb.data(), a.data(), col.data(), kind.data(), 2};
    }
};

} // namespace

TEST(CompositeQuadrature, TheSweepAgreesWithTheDirectPathAtTheExtremes) {
    // Groups of 30-300 thick hard surfaces that all overlap (every interval holds more than 12),
    // some log samples and mattes among them, at depth scales 1e-30 and 1e6, alphas near 0 and 1:
    // the sweep (the new quadrature) against the direct path (the old one), per sample too.
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(0, 1);
    int trial = 0;
    for (double scale : {1e-30, 1.0, 1e6})
        for (int alphas = 0; alphas < 3; ++alphas)
            for (int n : {30, 120, 300}) {
                Group g;
                for (int i = 0; i < n; ++i) {
                    const double zf = scale * (i * 1e-3 + 0.01 * u(rng));
                    const double zb = zf + scale * (1.0 + u(rng));
                    double a = alphas == 0   ? 1e-12 * u(rng)
                               : alphas == 1 ? 1.0 - 1e-12 * u(rng)
                                             : (u(rng) < 0.3 ? 1.0 : u(rng));
                    std::uint8_t kind = kKindHard;
                    if (u(rng) < 0.1) kind = 0; // a log sample
                    if (kind == 0 && a >= 1.0) a = 0.5;
                    if (u(rng) < 0.1) kind |= kKindMatte;
                    g.add(zf, zb, a, a * u(rng), a * u(rng), kind);
                }
                const SampleSet set = g.set();
                const std::size_t count = g.index.size();
                std::vector<double> da(count), dc(2 * count), wa(count), wc(2 * count);
                SampleContributions direct{da.data(), dc.data()}, sweep{wa.data(), wc.data()};
                double dcol[2], wcol[2];
                KernelScratch s1, s2;
                const CompositeResult d =
                    compositeDirect(set, g.index.data(), count, 0, dcol, s1, &direct);
                const CompositeResult w =
                    compositeSweep(set, g.index.data(), count, wcol, s2, &sweep);
                EXPECT_NEAR(w.alpha, d.alpha, 1e-12) << "trial " << trial;
                EXPECT_NEAR(wcol[0], dcol[0], 1e-12) << "trial " << trial;
                EXPECT_NEAR(wcol[1], dcol[1], 1e-12) << "trial " << trial;
                EXPECT_EQ(w.zNearest, d.zNearest) << "trial " << trial;
                for (std::size_t k = 0; k < count; ++k) {
                    EXPECT_NEAR(wa[k], da[k], 1e-12) << "trial " << trial << " k " << k;
                    EXPECT_NEAR(wc[2 * k], dc[2 * k], 1e-12) << "trial " << trial << " k " << k;
                }
                // Alphas near 0 on 300 surfaces: the result is their sum to first order.
                if (alphas == 0) EXPECT_GT(w.alpha, 0.0);
                ++trial;
            }
}
