// The sample limit by the queue (CollapseSearch::Queue): the limit is met, the guarantees of
// docs/collapse.md hold (mattes apart, volumes and hard surfaces apart until K forces them), the
// flattened error stays near the exact greedy's, the bits do not depend on threads, and a pixel
// of thousands of overlapping volumes costs a near-linear number of steps.
#include "collapse_fixtures.h"
#include "compare.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/flags.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>

#include <gtest/gtest.h>

#include <random>

using namespace deep;
using deeptest::denseImage;

namespace {

CollapseOptions queue(int k) {
    CollapseOptions o;
    o.maxSamples = k;
    o.search = CollapseSearch::Queue;
    return o;
}

using deeptest::onePixel;
using S = deeptest::OnePixelSample;

// n overlapping log volumes with random masks, fronts in [0, 1), each 10 deep.
DeepImage overlappingVolumes(int n) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<S> s;
    for (int i = 0; i < n; ++i) {
        const float z = u(rng), a = 0.02f + 0.1f * u(rng);
        s.push_back({rng() | 1, z, z + 10.0f, a, a * u(rng), a * u(rng), a * u(rng), kFlagsNone});
    }
    return onePixel(s);
}

} // namespace

TEST(CollapseQueue, MeetsTheLimitNearTheGreedysError) {
    const DeepImage in = denseImage({});
    for (int k : {1, 2, 4, 8, 16}) {
        CollapseStats stats;
        const DeepImage out = collapse(in, queue(k), &stats);
        for (std::size_t p = 0; p < out.pixelCount(); ++p)
            ASSERT_LE(out.sampleCount(p), std::uint32_t(k));
        EXPECT_EQ(stats.pixelsOverLimit, 0u);
        EXPECT_GT(stats.limitMerges, 0u);
        EXPECT_EQ(deeptest::collapseStructureProblem(in, out), "");
        CollapseOptions greedy = queue(k);
        greedy.search = CollapseSearch::Greedy;
        const double mine = flattenDifference(in, out).mean;
        const double theirs = flattenDifference(in, collapse(in, greedy)).mean;
        // 64 pixels: a few choices move the mean (on bench/run_collapse.sh's inputs the
        // queue stays within 1.2x, docs/collapse.md).
        EXPECT_LE(mine, 1.3 * theirs + 1e-6) << "K " << k;
    }
}

TEST(CollapseQueue, MattesStayApartAndVolumesMeetSurfacesOnlyWhenForced) {
    std::vector<S> s;
    for (int k = 0; k < 8; ++k) {
        const Mask bit = Mask(1) << (8 * k);
        s.push_back({bit, 1.0f + 0.1f * k, 1.5f + 0.1f * k, 0.3f, 0.1f, 0.2f, 0.1f, kFlagsNone});
        s.push_back({bit, 4.0f + k, 4.0f + k, 0.8f, 0.5f, 0.1f, 0.3f, kFlagHardSurface});
        s.push_back({bit, 3.0f, 3.0f, 0.5f, 0, 0, 0, kFlagHardSurface | kFlagMatte});
    }
    const DeepImage in = onePixel(s);
    auto kinds = [](const DeepImage& out) {
        int volume = 0, hard = 0, matte = 0;
        for (std::size_t i = 0; i < out.sampleCount(); ++i) {
            const Flags f = out.flags()[i];
            (isMatte(f) ? matte : isHardSurface(f) ? hard : volume) += 1;
        }
        return std::array<int, 3>{volume, hard, matte};
    };
    const DeepImage three = collapse(in, queue(3));
    EXPECT_EQ(kinds(three), (std::array<int, 3>{1, 1, 1}));
    CollapseStats stats;
    const DeepImage two = collapse(in, queue(1), &stats);
    EXPECT_EQ(kinds(two)[2], 1); // the matte never merges
    EXPECT_EQ(two.sampleCount(), 2u);
    EXPECT_EQ(stats.pixelsOverLimit, 1u);
}

TEST(CollapseQueue, SmallPixelsAreMeasuredExactly) {
    // Below the exact phase's threshold every merge is measured with the kernel: the flattened
    // change is the measured cost (one merge here, so no triangle inequality in between).
    std::vector<S> s;
    for (int k = 0; k < 64; ++k)
        if (k % 2) s.push_back({Mask(1) << k, 1, 1, 0.5f, 0.5f, 0, 0, kFlagHardSurface});
    s.push_back({kMaskFull, 2, 2, 0.5f, 0, 0, 0, kFlagHardSurface | kFlagMatte});
    s.push_back({kMaskFull, 3, 3, 1, 0, 0, 1, kFlagHardSurface});
    CollapseOptions o = queue(2);
    o.colorTolerance.reset(); // the red hits cluster into one sample: three samples, one merge
    o.alphaTolerance.reset();
    CollapseStats stats;
    const DeepImage in = onePixel(s);
    const DeepImage out = collapse(in, o, &stats);
    ASSERT_EQ(out.sampleCount(), 2u);
    EXPECT_EQ(stats.limitMerges, 1u);
    const double error = flattenDifference(in, out).max;
    EXPECT_GT(error, 0.01);
    EXPECT_NEAR(error, stats.maxMergeCost, 1e-6);
}

TEST(CollapseQueue, ThreadCountDoesNotChangeTheBits) {
    const DeepImage in = denseImage({});
    CollapseOptions o = queue(3);
    o.threads = 1;
    const DeepImage one = collapse(in, o);
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(one, collapse(in, o)), "");
}

TEST(CollapseQueue, ThousandsOfOverlappingVolumesCostNearLinearSteps) {
    // 2,000 mutually overlapping volumes to K = 4 within 40,000 steps a sample; the exact greedy
    // passes that limit (it measures every candidate with the kernel on every sample). Both
    // without the volume bins, which would leave them little to do (volume_bins_test.cpp).
    const DeepImage in = overlappingVolumes(2000);
    CollapseOptions o = queue(4);
    o.volumeBins = false;
    o.threads = 1;
    o.limits.maxPiecesPerPixel = 0;
    o.limits.maxStepsPerPixel = 2000 * 40000;
    CollapseStats stats;
    const DeepImage out = collapse(in, o, &stats);
    EXPECT_EQ(out.sampleCount(), 4u);
    EXPECT_EQ(stats.limitMerges, 1996u);
    o.search = CollapseSearch::Greedy;
    EXPECT_THROW(collapse(in, o), Error);
}
