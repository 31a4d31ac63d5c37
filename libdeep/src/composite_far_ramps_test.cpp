// FarRamps (the far hard surfaces' product as power sums) and the sweep's intervals that use it:
// against direct sums, the direct path, and closed forms, at depth scales 1e-30 to 1e6 and
// alphas near 0 and 1.
#include "composite_far_ramps.h"
#include "composite_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace deep::detail;

TEST(CompositeFarRamps, PowerSumsGiveTheProductAndTheRatesAfterAddsAndRemoves) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(0, 1);
    for (double scale : {1e-30, 1.0, 1e6}) {
        const double c = 3.0 * scale, radius = 2.0 * scale;
        FarRamps f;
        f.reset(c, radius, 2);
        std::vector<double> d, wa, w0, w1;
        std::vector<char> kept;
        for (int j = 0; j < 4000; ++j) {
            // Roots from the radius to 1e4 times it; a third of the surfaces leave again.
            d.push_back(radius * std::pow(10.0, 4.0 * u(rng)));
            wa.push_back(u(rng) < 0.1 ? 0.0 : 1.0);
            w0.push_back(u(rng));
            w1.push_back(u(rng) - 0.5);
            const double w[2] = {w0.back(), w1.back()};
            f.add(d.back(), wa.back(), w, 1.0);
            kept.push_back(u(rng) < 0.67);
        }
        for (std::size_t j = 0; j < d.size(); ++j)
            if (!kept[j]) {
                const double w[2] = {w0[j], w1[j]};
                f.add(d[j], wa[j], w, -1.0);
            }
        for (double y : {0.0, 1e-6, 0.01, 0.07, FarRamps::kRatio}) {
            // Directly, in long double: sum log((r - z) / (r - c)) = sum log1p(-x / d), and the
            // weighted sums of 1 / (r - z), times the radius.
            const long double x = static_cast<long double>(y) * radius;
            long double logp = 0.0L, ra = 0.0L, r0 = 0.0L, r1 = 0.0L, r = 0.0L, terms = 0.0L;
            for (std::size_t j = 0; j < d.size(); ++j) {
                if (!kept[j]) continue;
                logp += std::log1p(-x / d[j]);
                terms += -std::log1p(-x / d[j]);
                const long double inv = radius / (d[j] - x);
                r += inv;
                ra += wa[j] * inv;
                r0 += w0[j] * inv;
                r1 += w1[j] * inv;
            }
            // Sums of 4000 terms in double (and subtractions, which leave an absolute error of
            // eps times what passed through): 2.3e-15 of the terms seen.
            const double tol = 1e-14 * double(terms) + 1e-300;
            EXPECT_NEAR(f.logProduct(y), double(logp), tol) << scale << " " << y;
            EXPECT_NEAR(f.rate(0, y), double(r), 1e-12 * double(r)) << scale << " " << y;
            EXPECT_NEAR(f.rate(1, y), double(ra), 1e-12 * double(r)) << scale << " " << y;
            EXPECT_NEAR(f.rate(2, y), double(r0), 1e-12 * double(r)) << scale << " " << y;
            EXPECT_NEAR(f.rate(3, y), double(r1), 1e-12 * double(r)) << scale << " " << y;
        }
        EXPECT_EQ(f.count, std::size_t(std::count(kept.begin(), kept.end(), 1)));
    }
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

struct Flat {
    CompositeResult r;
    double color[2];
    std::uint64_t steps = 0;
};

// The sweep without per-sample shares (which takes the far sums), or the direct path's general
// loop (with shares: every interval visits every active sample).
Flat flatten(Group& g, bool sweep) {
    const SampleSet set = g.set();
    const std::size_t n = g.index.size();
    Flat f;
    KernelScratch sc;
    if (sweep) {
        f.r = compositeSweep(set, g.index.data(), n, f.color, sc);
    } else {
        std::vector<double> a(n), c(2 * n);
        SampleContributions out{a.data(), c.data()};
        f.r = compositeDirect(set, g.index.data(), n, 0, f.color, sc, &out);
    }
    f.steps = sc.steps;
    return f;
}

} // namespace

TEST(CompositeFarRamps, AllOverlappingHardSurfacesGiveTheProductOfTheirTransmittances) {
    // n hard surfaces over one common stretch and beyond, at three depth scales: what gets
    // through is prod (1 - a_i), and colour / alpha (0.5 and 0.25 for every sample) is kept.
    for (double scale : {1e-30, 1.0, 1e6})
        for (int n : {200, 3000}) {
            Group g;
            double keep = 1.0;
            for (int i = 0; i < n; ++i) {
                const double a = 0.0001 + 0.0002 * (i % 7);
                g.add(scale * i * 1e-3, scale * (i * 1e-3 + 10.0), a, 0.5 * a, 0.25 * a, kKindHard);
                keep *= 1.0 - a;
            }
            const Flat w = flatten(g, true);
            EXPECT_NEAR(w.r.alpha, 1.0 - keep, 1e-12) << scale << " " << n;
            EXPECT_NEAR(w.color[0], 0.5 * w.r.alpha, 1e-12) << scale << " " << n;
            EXPECT_NEAR(w.color[1], 0.25 * w.r.alpha, 1e-12) << scale << " " << n;
            EXPECT_EQ(w.r.zNearest, 0.0);
            // Linear work: ~2n intervals of at most 6 panels of 16 nodes, 10 steps a node.
            EXPECT_LT(w.steps, std::uint64_t(n) * 2 * 96 * 12);
        }
}

TEST(CompositeFarRamps, TheSweepAgreesWithTheDirectPathAtTheExtremes) {
    // 60-400 thick hard surfaces that all overlap, mattes, log samples and transparent surfaces
    // among them, at depth scales 1e-30 and 1e6, alphas near 0, near 1 and mixed: the sweep with
    // the far sums against the direct path's general loop.
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> u(0, 1);
    int trial = 0;
    for (double scale : {1e-30, 1.0, 1e6})
        for (int alphas = 0; alphas < 3; ++alphas)
            for (int n : {60, 200, 400}) {
                Group g;
                for (int i = 0; i < n; ++i) {
                    const double zf = scale * (i * 1e-3 + 0.01 * u(rng));
                    const double zb = zf + scale * (1.0 + 10.0 * u(rng));
                    double a = alphas == 0   ? 1e-9 * u(rng)
                               : alphas == 1 ? 1.0 - 1e-9 * u(rng)
                                             : (u(rng) < 0.05 ? 1.0 : 0.01 * u(rng));
                    std::uint8_t kind = kKindHard;
                    const double v = u(rng);
                    if (v < 0.05) kind = 0; // a log sample
                    if (v > 0.97) a = 0.0;  // pure emission
                    if (kind == 0 && a >= 1.0) a = 0.5;
                    if (u(rng) < 0.1) kind |= kKindMatte;
                    g.add(zf, zb, a, a * u(rng), a > 0.0 ? a * u(rng) : 0.01, kind);
                }
                const Flat d = flatten(g, false), w = flatten(g, true);
                // Relative, so that the results of alphas near 0 (~1e-7) are checked too.
                auto tol = [](double v) { return 1e-11 * std::abs(v) + 1e-20; };
                EXPECT_NEAR(w.r.alpha, d.r.alpha, tol(d.r.alpha)) << "trial " << trial;
                EXPECT_NEAR(w.color[0], d.color[0], tol(d.color[0])) << "trial " << trial;
                EXPECT_NEAR(w.color[1], d.color[1], tol(d.color[1])) << "trial " << trial;
                EXPECT_EQ(w.r.zNearest, d.r.zNearest) << "trial " << trial;
                ++trial;
            }
}
