// The volume pre-pass of the sample limit (volume_bins.h): on analytic fog it keeps the flattened
// pixel within float rounding, it keeps mattes and hard surfaces apart and no hit inside a
// binned sample in the subpixels it covers (surfaces cutting only their own subpixels), it does
// not depend on the order of the hits, and a pixel of 10,000 overlapping volumes finishes within
// a work limit that the search alone passes.
#include "collapse_fixtures.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/flags.h>
#include <deep/flatten_difference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace deep;

namespace {

using deeptest::onePixel;
using S = deeptest::OnePixelSample;

// Homogeneous fog of extinction `sigma` from depth 1 to 3 on every subpixel ray, each ray cut
// into `perRay` consecutive segments at jittered depths (the renderer's per-ray segments).
std::vector<S> fog(int perRay, float sigma, Flags flags, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<S> s;
    for (int r = 0; r < 64; ++r) {
        std::vector<double> cuts{1.0, 3.0};
        for (int k = 1; k < perRay; ++k) cuts.push_back(1.0 + 2.0 * u(rng));
        std::sort(cuts.begin(), cuts.end());
        for (int k = 0; k < perRay; ++k) {
            const float zf = float(cuts[std::size_t(k)]), zb = float(cuts[std::size_t(k) + 1]);
            if (!(zb > zf)) continue;
            const float a = float(-std::expm1(-double(sigma) * (double(zb) - double(zf))));
            s.push_back({Mask(1) << r, zf, zb, a, 0.7f * a, 0.75f * a, 0.8f * a, flags});
        }
    }
    return s;
}

CollapseOptions limited(int k) {
    CollapseOptions o = CollapseOptions::recommended();
    o.maxSamples = k;
    o.threads = 1;
    return o;
}

} // namespace

TEST(VolumeBins, AnalyticFogFlattensWithinFloatRounding) {
    // Every ray crosses the same homogeneous medium, so every subpixel's composite in a bin is
    // the same and the bins lose nothing flat: the bound is float rounding (1e-6), against the
    // search alone at 1e-4 or more on the same pixel.
    const DeepImage in = onePixel(fog(4, 0.8f, kFlagsNone, 1));
    for (int k : {4, 16}) {
        CollapseStats stats;
        const DeepImage out = collapse(in, limited(k), &stats);
        EXPECT_LE(out.sampleCount(), std::size_t(k)) << "K " << k;
        EXPECT_EQ(stats.limitMerges, 0u) << "K " << k; // the bins alone met K
        EXPECT_LE(flattenDifference(in, out).max, 1e-6) << "K " << k;
        float front = 1e9f, back = -1e9f;
        for (std::size_t i = 0; i < out.sampleCount(); ++i) {
            front = std::min(front, out.zFront()[i]);
            back = std::max(back, out.zBack()[i]);
            EXPECT_EQ(out.masks()[i], kMaskFull);
        }
        EXPECT_FLOAT_EQ(front, 1.0f);
        EXPECT_FLOAT_EQ(back, 3.0f);
    }
}

TEST(VolumeBins, JitteredFogStaysNearTheSearchAlone) {
    // Rays entering and leaving the fog at jittered depths: subpixels of a bin differ in alpha
    // and are grouped within the alpha tolerance, then groups of a bin merge down to K. Measured
    // 2.3e-5 against the search alone's 2.0e-5: bounded here at 1e-4 and 1.5x.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<S> s;
    for (int r = 0; r < 64; ++r) {
        float z = 1.0f + 0.3f * u(rng);
        for (int k = 0; k < 4; ++k) {
            const float len = 0.4f + 0.3f * u(rng), a = 1.0f - std::exp(-0.3f * len);
            s.push_back({Mask(1) << r, z, z + len, a, 0.7f * a, 0.75f * a, 0.8f * a, kFlagsNone});
            z += len;
        }
    }
    const DeepImage in = onePixel(s);
    const DeepImage binned = collapse(in, limited(16));
    CollapseOptions alone = limited(16);
    alone.volumeBins = false;
    const double mine = flattenDifference(in, binned).max;
    const double theirs = flattenDifference(in, collapse(in, alone)).max;
    EXPECT_LE(binned.sampleCount(), 16u);
    EXPECT_LT(mine, 1e-4);
    EXPECT_LT(mine, 1.5 * theirs);
}

TEST(VolumeBins, MattesAndHardSurfacesStayApartAndNoHitLiesInsideABin) {
    std::vector<S> s = fog(4, 0.5f, kFlagsNone, 7);
    const std::vector<S> matte = fog(4, 0.3f, kFlagMatte, 8);
    s.insert(s.end(), matte.begin(), matte.end());
    // Eight opaque-ish hard points inside the fog, each on one row of subpixels.
    for (int k = 0; k < 8; ++k)
        s.push_back({Mask(0xFF) << (8 * k), 1.2f + 0.2f * k, 1.2f + 0.2f * k, 0.6f, 0.3f, 0.1f,
                     0.2f, kFlagHardSurface});
    const DeepImage in = onePixel(s);
    CollapseStats stats;
    // K = 96: the bins alone meet it (each row's cut subpixels are their own class), so no merge
    // of the search may stretch a sample over a point.
    const DeepImage out = collapse(in, limited(96), &stats);
    EXPECT_EQ(stats.limitMerges, 0u);
    int hard = 0, mattes = 0, volumes = 0;
    for (std::size_t i = 0; i < out.sampleCount(); ++i) {
        const Flags f = out.flags()[i];
        if (isHardSurface(f)) {
            ++hard;
            continue;
        }
        (isMatte(f) ? mattes : volumes) += 1;
        // The layering rule: no hard point strictly inside a binned volume it shares subpixels
        // with.
        for (int k = 0; k < 8; ++k) {
            const float z = 1.2f + 0.2f * k;
            if (out.masks()[i] & (Mask(0xFF) << (8 * k)))
                EXPECT_FALSE(out.zFront()[i] < z && z < out.zBack()[i])
                    << "sample " << i << " [" << out.zFront()[i] << ", " << out.zBack()[i]
                    << "] holds the point at " << z;
        }
    }
    EXPECT_EQ(hard, 8); // left alone, one sample each
    EXPECT_GT(mattes, 0);
    EXPECT_GT(volumes, 0);
    EXPECT_LE(out.sampleCount(), 96u);
    EXPECT_LE(flattenDifference(in, out).max, 1e-5);
}

namespace {

// Jittered fog (4 segments a ray) behind which, in every subpixel, three opaque-ish surfaces lie
// at depths 1.5, 2.0 and 2.5 jittered by 0.1% per ray (within the recommended 1%), each with
// the ray's fog cut there: the renderer's fog with objects seen through it.
std::vector<S> fogThroughSurfaces(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<S> s;
    for (int r = 0; r < 64; ++r) {
        std::vector<double> cuts{1.0, 3.0};
        for (int k = 0; k < 3; ++k) cuts.push_back(1.0 + 2.0 * u(rng));
        for (const double layer : {1.5, 2.0, 2.5}) {
            const float z = float(layer * (1.0 + 0.001 * u(rng)));
            cuts.push_back(z);
            s.push_back({Mask(1) << r, z, z, 0.5f, 0.2f, 0.3f, 0.1f, kFlagHardSurface});
        }
        std::sort(cuts.begin(), cuts.end());
        for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
            const float zf = float(cuts[k]), zb = float(cuts[k + 1]);
            if (!(zb > zf)) continue;
            const float a = float(-std::expm1(-0.6 * (double(zb) - double(zf))));
            s.push_back({Mask(1) << r, zf, zb, a, 0.7f * a, 0.75f * a, 0.8f * a, kFlagsNone});
        }
    }
    return s;
}

} // namespace

TEST(VolumeBins, ASurfaceCutsOnlyTheBinsOfItsOwnSubpixels) {
    // 192 surface hits inside the fog's run: as boundaries of every subpixel they would make more
    // bins than half the volumes and the bins would give up. Cutting only their own subpixels,
    // the subpixels cut alike (one layer a surface) keep one range a segment, the surfaces
    // cluster into their three layers, and K = 16 is met without a merge of the search.
    const std::vector<S> s = fogThroughSurfaces(4);
    const DeepImage in = onePixel(s);
    CollapseStats stats;
    const DeepImage out = collapse(in, limited(16), &stats);
    EXPECT_EQ(stats.limitMerges, 0u);
    EXPECT_LE(out.sampleCount(), 16u);
    int hard = 0;
    for (std::size_t i = 0; i < out.sampleCount(); ++i) {
        if (isHardSurface(out.flags()[i])) {
            ++hard;
            continue;
        }
        // No surface hit strictly inside a volume sample in a subpixel both cover.
        for (const S& h : s)
            if (isHardSurface(h.flags) && (out.masks()[i] & h.mask))
                EXPECT_FALSE(out.zFront()[i] < h.zf && h.zf < out.zBack()[i])
                    << "sample " << i << " [" << out.zFront()[i] << ", " << out.zBack()[i]
                    << "] holds the surface at " << h.zf;
    }
    EXPECT_EQ(hard, 3);
    // Homogeneous fog: float rounding (measured 6e-8), against the search alone's 2.3e-3 after
    // 623 merges.
    CollapseOptions alone = limited(16);
    alone.volumeBins = false;
    CollapseStats aloneStats;
    const double mine = flattenDifference(in, out).max;
    const double theirs = flattenDifference(in, collapse(in, alone, &aloneStats)).max;
    EXPECT_GT(aloneStats.limitMerges, 100u);
    EXPECT_LT(mine, 1e-6);
    EXPECT_LT(mine, theirs);
}

TEST(VolumeBins, SubpixelCutsDoNotDependOnTheOrderOfTheHits) {
    std::vector<S> s = fogThroughSurfaces(9);
    const DeepImage in = onePixel(s);
    std::mt19937_64 rng(3);
    std::shuffle(s.begin(), s.end(), rng);
    CollapseStats stats;
    const DeepImage a = collapse(in, limited(16), &stats), b = collapse(onePixel(s), limited(16));
    EXPECT_EQ(stats.limitMerges, 0u); // the bins engaged
    ASSERT_EQ(a.sampleCount(), b.sampleCount());
    for (std::size_t i = 0; i < a.sampleCount(); ++i) {
        EXPECT_EQ(a.zFront()[i], b.zFront()[i]);
        EXPECT_EQ(a.zBack()[i], b.zBack()[i]);
        EXPECT_EQ(a.masks()[i], b.masks()[i]);
        EXPECT_EQ(a.flags()[i], b.flags()[i]);
        for (int c = 0; c < 4; ++c) EXPECT_EQ(a.channelData(c)[i], b.channelData(c)[i]);
    }
}

TEST(VolumeBins, OrderOfTheHitsDoesNotChangeTheBits) {
    std::vector<S> s = fog(3, 0.6f, kFlagsNone, 11);
    const DeepImage in = onePixel(s);
    std::mt19937_64 rng(2);
    std::shuffle(s.begin(), s.end(), rng);
    const DeepImage a = collapse(in, limited(8)), b = collapse(onePixel(s), limited(8));
    ASSERT_EQ(a.sampleCount(), b.sampleCount());
    for (std::size_t i = 0; i < a.sampleCount(); ++i) {
        EXPECT_EQ(a.zFront()[i], b.zFront()[i]);
        EXPECT_EQ(a.zBack()[i], b.zBack()[i]);
        EXPECT_EQ(a.masks()[i], b.masks()[i]);
        for (int c = 0; c < 4; ++c) EXPECT_EQ(a.channelData(c)[i], b.channelData(c)[i]);
    }
}

TEST(VolumeBins, TenThousandOverlappingVolumesFinishWithinTheirWorkLimit) {
    // 10,000 mutually overlapping volumes with random masks to K = 4 within 2,000 steps a sample
    // (pieces times mask bits, plus the sorts); the queue alone passes that limit.
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<S> s;
    for (int i = 0; i < 10000; ++i) {
        const float z = u(rng), a = 0.02f + 0.1f * u(rng);
        s.push_back({rng() | 1, z, z + 10.0f, a, a * u(rng), a * u(rng), a * u(rng), kFlagsNone});
    }
    const DeepImage in = onePixel(s);
    CollapseOptions o;
    o.maxSamples = 4;
    o.threads = 1;
    o.limits.maxPiecesPerPixel = 0;
    o.limits.maxStepsPerPixel = 10000 * 2000;
    const DeepImage out = collapse(in, o);
    EXPECT_LE(out.sampleCount(), 4u);
    o.volumeBins = false;
    EXPECT_THROW(collapse(in, o), Error);
}
