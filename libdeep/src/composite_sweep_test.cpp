#include "composite_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

using namespace deep::detail;

namespace {

// Samples of one subpixel, sorted by (zf, zb) through `index`, as composite() takes them.
struct Samples {
    std::vector<double> zf, zb, a, col;
    std::vector<std::uint8_t> kind;
    std::vector<std::uint32_t> index;
    int nc = 2;

    void add(double f, double b, double alpha, double c0, double c1, std::uint8_t k = 0) {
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
        std::sort(index.begin(), index.end(), [&](std::uint32_t x, std::uint32_t y) {
            return zf[x] < zf[y] || (zf[x] == zf[y] && zb[x] < zb[y]);
        });
        return {zf.data(), zb.data(), a.data(), col.data(), kind.data(), nc};
    }
};

struct Outcome {
    CompositeResult r;
    double color[2];
    std::vector<double> alpha, share; // per position: alpha, then colour channel 0
};

Outcome run(Samples& s, bool sweep) {
    const SampleSet set = s.set();
    const std::size_t n = s.index.size();
    Outcome o;
    o.alpha.resize(n);
    std::vector<double> cc(2 * n);
    SampleContributions contrib{o.alpha.data(), cc.data()};
    KernelScratch scratch;
    o.r = sweep ? compositeSweep(set, s.index.data(), n, o.color, scratch, &contrib)
                : compositeDirect(set, s.index.data(), n, 0, o.color, scratch, &contrib);
    for (std::size_t k = 0; k < n; ++k) o.share.push_back(cc[2 * k]);
    return o;
}

} // namespace

TEST(CompositeSweep, MatchesTheDirectPathOnRandomOverlaps) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 300; ++trial) {
        Samples s;
        const int n = 25 + trial % 120;
        const bool hardToo = trial % 3 != 0; // a third of the sets hold only log samples
        for (int i = 0; i < n; ++i) {
            // Quantised depths, so that boundaries coincide, with points and long volumes.
            const double zf = std::floor(u(rng) * 40) * 0.25;
            const double zb = zf + (u(rng) < 0.2 ? 0.0 : std::floor(u(rng) * 20) * 0.25);
            double a = u(rng) < 0.05 ? 0.0 : u(rng) * 0.6;
            std::uint8_t kind = std::uint8_t(u(rng) < 0.1 ? kKindMatte : 0);
            if (hardToo && u(rng) < 0.3) {
                kind |= kKindHard;
                if (u(rng) < 0.2) a = 1.0;
            }
            s.add(zf, zb, a, a * u(rng), a > 0 ? a * u(rng) : 0.05 * u(rng), kind);
        }
        const Outcome d = run(s, false), w = run(s, true);
        EXPECT_NEAR(w.r.alpha, d.r.alpha, 1e-12) << "trial " << trial;
        EXPECT_NEAR(w.color[0], d.color[0], 1e-12) << "trial " << trial;
        EXPECT_NEAR(w.color[1], d.color[1], 1e-12) << "trial " << trial;
        EXPECT_EQ(w.r.zNearest, d.r.zNearest) << "trial " << trial;
        double sum = 0.0;
        for (std::size_t k = 0; k < d.alpha.size(); ++k) {
            EXPECT_NEAR(w.alpha[k], d.alpha[k], 1e-12) << "trial " << trial << " k " << k;
            EXPECT_NEAR(w.share[k], d.share[k], 1e-12) << "trial " << trial << " k " << k;
            sum += w.alpha[k];
        }
        EXPECT_NEAR(sum, w.r.alpha, 1e-12);
    }
}

TEST(CompositeSweep, AllOverlappingVolumesGiveTheProductOfTheirTransmittances) {
    // n volumes over one common stretch and beyond: whatever the overlap, what gets through is
    // prod (1 - a_i).
    Samples s;
    double keep = 1.0;
    for (int i = 0; i < 2000; ++i) {
        const double a = 0.001 + 0.002 * (i % 7);
        s.add(i * 0.001, i * 0.001 + 10.0, a, 0.5 * a, 0.25 * a);
        keep *= 1.0 - a;
    }
    const Outcome w = run(s, true);
    EXPECT_NEAR(w.r.alpha, 1.0 - keep, 1e-12);
    // Colour / alpha is 0.5 and 0.25 for every sample, so it is for the result.
    EXPECT_NEAR(w.color[0], 0.5 * w.r.alpha, 1e-12);
    EXPECT_NEAR(w.color[1], 0.25 * w.r.alpha, 1e-12);
    EXPECT_EQ(w.r.zNearest, 0.0);
}

TEST(CompositeSweep, ThinDensePuffsInsideAFaintFogLeaveTheFogExact) {
    // A fog 1e6 deep (rate ~7e-7) and 40 puffs 1e-9 thick (rates ~4e8, ~1e15 times larger):
    // uncompensated running sums would keep an error of ~eps * 4e8 = 1e-7 in the fog's rate
    // after each puff, a relative error of 15%.
    Samples s;
    s.add(0.0, 1e6, 0.5, 0.3, 0.1);
    double keep = 0.5;
    for (int p = 0; p < 40; ++p) {
        s.add(1000.0 + 20000.0 * p, 1000.0 + 20000.0 * p + 1e-9, 0.3, 0.2, 0.0);
        keep *= 0.7;
    }
    // Enough faint companions that the sweep takes it (and the sums never empty).
    for (int i = 0; i < 30; ++i) s.add(0.5 * i, 2e6, 1e-4, 1e-4, 1e-4);
    for (int i = 0; i < 30; ++i) keep *= 1.0 - 1e-4;
    const Outcome d = run(s, false), w = run(s, true);
    EXPECT_NEAR(w.r.alpha, 1.0 - keep, 1e-12);
    EXPECT_NEAR(w.r.alpha, d.r.alpha, 1e-13);
    EXPECT_NEAR(w.color[0], d.color[0], 1e-13);
    EXPECT_NEAR(w.color[1], d.color[1], 1e-13);
    // The fog (position 0), each puff and each companion: the same share to 1e-10 of itself.
    for (std::size_t k = 0; k < d.alpha.size(); ++k)
        EXPECT_NEAR(w.alpha[k], d.alpha[k], 1e-10 * d.alpha[k]) << k;
    EXPECT_GT(d.alpha[0], 0.03);
}

TEST(CompositeSweep, ExtremeRateRatiosAreRecomputedExactly) {
    // Puffs 1e-30 thick at the fog's front: rates ~5e29, 1e31 times the fog's, past what
    // compensation alone keeps (eps^2 * 5e29 ~ 6e-3 against a rate of 0.07).
    Samples s;
    s.add(0.0, 10.0, 0.5, 0.25, 0.25);
    double keep = 0.5;
    for (int p = 0; p < 30; ++p) {
        s.add((2 * p + 1) * 1e-30, (2 * p + 2) * 1e-30, 0.4, 0.1, 0.3);
        keep *= 0.6;
    }
    const Outcome d = run(s, false), w = run(s, true);
    EXPECT_NEAR(w.r.alpha, 1.0 - keep, 1e-12);
    EXPECT_NEAR(w.r.alpha, d.r.alpha, 1e-13);
    EXPECT_NEAR(w.color[0], d.color[0], 1e-13);
    EXPECT_NEAR(w.alpha[0], d.alpha[0], 1e-12 * d.alpha[0]);
}

TEST(CompositeSweep, TransparentVolumesOnlyEmitAndOpaqueSurfacesStopTheSweep) {
    Samples s;
    for (int i = 0; i < 30; ++i) s.add(0.1 * i, 5.0, 0.0, 0.01, 0.02); // pure emission
    Outcome w = run(s, true);
    EXPECT_EQ(w.r.alpha, 0.0);
    EXPECT_NEAR(w.color[0], 0.30, 1e-12);
    EXPECT_NEAR(w.color[1], 0.60, 1e-12);
    // An opaque hard surface over [1, 2] inside them: everything behind 2 is hidden.
    s.add(1.0, 2.0, 1.0, 1.0, 0.0, kKindHard);
    for (int i = 0; i < 5; ++i) s.add(3.0 + i, 3.0 + i, 0.5, 0.5, 0.5);
    const Outcome d = run(s, false);
    w = run(s, true);
    EXPECT_NEAR(w.r.alpha, 1.0, 1e-12);
    EXPECT_NEAR(w.color[0], d.color[0], 1e-13);
    EXPECT_NEAR(w.color[1], d.color[1], 1e-13);
    for (std::size_t k = 0; k < w.alpha.size(); ++k)
        if (s.zf[s.index[k]] >= 3.0) EXPECT_EQ(w.alpha[k], 0.0);
}

TEST(CompositeSweep, CountsItsStepsAgainstTheLimit) {
    Samples s;
    for (int i = 0; i < 1000; ++i) s.add(i * 0.01, i * 0.01 + 5.0, 0.01, 0.01, 0.01);
    const SampleSet set = s.set();
    double out[2];
    KernelScratch scratch;
    compositeSweep(set, s.index.data(), s.index.size(), out, scratch);
    // Starts, ends and ~2n intervals: linear in n.
    EXPECT_GT(scratch.steps, 3000u);
    EXPECT_LT(scratch.steps, 6000u);
    scratch.steps = 0;
    scratch.stepLimit = 2000;
    EXPECT_THROW(compositeSweep(set, s.index.data(), s.index.size(), out, scratch),
                 StepLimitExceeded);
}

TEST(CompositeSweep, PointSamplesAtInfinityAndUnsortedBacks) {
    // Backs out of the order of the fronts (the heap of ends), an opaque surface that stops the
    // sweep early, and point samples at +inf: the direct path's values.
    Samples s;
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 40; ++i) {
        const double zf = 4 * u(rng);
        s.add(zf, zf + 3 * u(rng), 0.2 * u(rng), 0.1 * u(rng), 0.1 * u(rng),
              std::uint8_t(u(rng) < 0.4 ? kKindHard : 0));
    }
    const double inf = std::numeric_limits<double>::infinity();
    s.add(inf, inf, 0.5, 0.25, 0.25);
    s.add(inf, inf, 0.5, 0.25, 0.25);
    Outcome d = run(s, false), w = run(s, true);
    EXPECT_NEAR(w.r.alpha, d.r.alpha, 1e-12);
    EXPECT_NEAR(w.color[0], d.color[0], 1e-12);
    for (std::size_t k = 0; k < d.alpha.size(); ++k) EXPECT_NEAR(w.alpha[k], d.alpha[k], 1e-12);
    s.add(2.0, 2.5, 1.0, 0.5, 0.5, kKindHard); // opaque at 2.5: nothing behind it counts
    d = run(s, false);
    w = run(s, true);
    EXPECT_NEAR(w.r.alpha, d.r.alpha, 1e-12);
    EXPECT_NEAR(w.color[1], d.color[1], 1e-12);
    for (std::size_t k = 0; k < d.alpha.size(); ++k) {
        EXPECT_NEAR(w.alpha[k], d.alpha[k], 1e-12);
        if (s.zf[s.index[k]] >= 2.5) EXPECT_EQ(w.alpha[k], 0.0);
    }
}
