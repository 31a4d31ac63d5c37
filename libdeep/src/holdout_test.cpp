#include "deep_builder.h"

#include <deep/flag_edit.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace deep;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

constexpr Flags kHard = kFlagHardSurface;

// The deferred route: mark the holdout matte, merge, flatten.
FlatImage viaMatte(const DeepImage& src, const DeepImage& mask) {
    DeepImage m = mask;
    setMatte(m, true);
    return flatten(merge({&src, &m}));
}

double maxDifference(const FlatImage& a, const FlatImage& b) {
    double d = 0.0;
    for (int c = 0; c < a.channelCount(); ++c) {
        if (a.channelNames()[std::size_t(c)] == "Z") continue;
        const int cb = b.findChannel(a.channelNames()[std::size_t(c)]);
        for (std::size_t i = 0; i < a.pixelCount(); ++i) d = std::max(d, double(std::fabs(a.plane(c)[i] - b.plane(cb)[i])));
    }
    return d;
}

float value(const DeepImage& img, const char* ch, std::size_t i) { return img.channelData(img.findChannel(ch))[i]; }

} // namespace

TEST(Holdout, HalfTransparentHoldoutInFrontHalvesTheSample) {
    const DeepImage src = makePixel({{2, 2, 1, 0, 0, 1, 0, kHard}});
    const DeepImage h = makePixel({{1, 1, 0, 0, 0, 0.5}});
    const DeepImage out = holdout(src, h);
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 0.5, 1e-7);
    EXPECT_NEAR(value(out, "R", 0), 0.5, 1e-7);
    EXPECT_EQ(out.zFront()[0], 2.0f);
}

TEST(Holdout, HoldoutBehindLeavesTheSampleUntouched) {
    const DeepImage src = makePixel({{1, 1, 0.3f, 0.2f, 0.1f, 0.6f}, {2, 3, 0.1f, 0.1f, 0.1f, 0.2f}});
    const DeepImage out = holdout(src, makePixel({{5, 5, 0, 0, 0, 1}}));
    ASSERT_EQ(out.sampleCount(), 2u);
    for (const char* ch : {"R", "G", "B", "A"})
        for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(value(out, ch, i), value(src, ch, i), 1e-7) << ch << i;
}

TEST(Holdout, PixelsWithoutHoldoutSamplesAreCopiedBitExact) {
    const DeepImage src = makeImage(2, 1, {{{1, 1, 0.3f, 0.2f, 0.1f, 0.6f, 0x1234, kHard}}, {{1, 2, 0.1f, 0, 0, 0.4f}}});
    const DeepImage h = makeImage(2, 1, {{}, {}});
    const DeepImage out = holdout(src, h);
    ASSERT_EQ(out.sampleCount(), 2u);
    EXPECT_EQ(out.masks()[0], 0x1234u);
    EXPECT_EQ(std::memcmp(out.channelData(0), src.channelData(0), 8), 0);
}

TEST(Holdout, VolumeHoldoutStraddlingAVolumeSplitsIt) {
    const DeepImage src = makePixel({{0, 4, 0.5f, 0.25f, 0, 0.75f}});
    const DeepImage h = makePixel({{2, 6, 0, 0, 0, 0.9f}});
    const DeepImage out = holdout(src, h);
    EXPECT_EQ(out.sampleCount(), 2u); // cut at the holdout's front
    EXPECT_EQ(out.zBack()[0], 2.0f);
    // The front part is untouched: 1 - 0.25^(1/2) = 0.5.
    EXPECT_NEAR(value(out, "A", 0), 0.5, 1e-7);
    EXPECT_LT(maxDifference(flatten(out), viaMatte(src, h)), 1e-6);
}

TEST(Holdout, HoldoutOnHalfThePixelSplitsTheMask) {
    const DeepImage src = makePixel({{2, 2, 1, 0, 0, 1, 0, kHard}});
    const DeepImage h = makePixel({{1, 1, 0, 0, 0, 1, kMaskLeftHalf, kHard}});
    const DeepImage out = holdout(src, h);
    ASSERT_EQ(out.sampleCount(), 1u); // the held-out half is dropped
    EXPECT_EQ(out.masks()[0], kMaskRightHalf);
    EXPECT_TRUE(out.hasMasks());
    const FlatImage f = flatten(out);
    EXPECT_NEAR(f.at(f.findChannel("A"), 0, 0), 0.5, 1e-7);
}

TEST(Holdout, AgreesWithTheDeferredMatteRoute) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0, 1);
    const Mask masks[] = {0, kMaskFull, kMaskLeftHalf, kMaskTopHalf, 0x00FF00FF00FF00FFULL, 0x8000000000000001ULL};
    auto randomImage = [&](bool hardOnly) {
        std::vector<std::vector<S>> pixels;
        for (int p = 0; p < 300; ++p) {
            std::vector<S> s;
            for (int i = 0; i < p % 6; ++i) {
                const float z = float(int(u(rng) * 8)) * 0.5f;
                const float len = u(rng) < 0.4f ? 0.0f : float(1 + int(u(rng) * 3)) * 0.5f;
                const float a = u(rng) < 0.15f ? 1.0f : u(rng);
                const Flags f = (hardOnly || u(rng) < 0.3f ? kHard : 0) | (u(rng) < 0.1f ? kFlagMatte : 0);
                s.push_back({z, z + len, a * u(rng), a * u(rng), a * u(rng), a, masks[int(u(rng) * 6)], f});
            }
            pixels.push_back(s);
        }
        return makeImage(20, 15, pixels);
    };
    const DeepImage src = randomImage(false), h = randomImage(false);
    const double d = maxDifference(flatten(holdout(src, h)), viaMatte(src, h));
    std::printf("[ holdout  ] max difference vs merge+matte+flatten: %.3g\n", d);
    EXPECT_LT(d, 1e-5);
    // Without hard-surface overlaps inside src the equality is exact to rounding.
    std::vector<std::vector<S>> vols;
    for (int p = 0; p < 300; ++p) {
        std::vector<S> s;
        for (int i = 0; i < p % 5; ++i) {
            const float z = float(i) * 2.0f + float(int(u(rng) * 2));
            const float a = u(rng);
            s.push_back({z, z + (u(rng) < 0.5f ? 0.0f : 1.0f), a * u(rng), a * u(rng), a * u(rng), a, masks[int(u(rng) * 6)], u(rng) < 0.5f ? kHard : 0});
        }
        vols.push_back(s);
    }
    const DeepImage disjoint = makeImage(20, 15, vols);
    EXPECT_LT(maxDifference(flatten(holdout(disjoint, h)), viaMatte(disjoint, h)), 1e-5);
    // Thread count does not change the bits.
    HoldoutOptions one;
    one.threads = 1;
    const DeepImage a = holdout(src, h, one), b = holdout(src, h);
    ASSERT_EQ(a.sampleCount(), b.sampleCount());
    EXPECT_EQ(std::memcmp(a.channelData(3), b.channelData(3), 4 * a.sampleCount()), 0);
}

TEST(Holdout, AgreesWithTheMatteRouteForEveryMixOfSampleKinds) {
    // Hard surfaces or not, mattes or not, masks or not, shared boundaries or not.
    for (int variant = 0; variant < 16; ++variant) {
        const bool hard = variant & 1, matte = variant & 2, masks = variant & 4, shared = variant & 8;
        std::mt19937 rng(100 + variant);
        std::uniform_real_distribution<float> u(0, 1);
        const Mask ms[] = {0, kMaskFull, kMaskLeftHalf, kMaskTopHalf};
        auto image = [&] {
            std::vector<std::vector<S>> pixels;
            for (int p = 0; p < 300; ++p) {
                std::vector<S> s;
                for (int i = 0; i < p % 6; ++i) {
                    const float z = shared ? float(int(u(rng) * 8)) * 0.5f : u(rng) * 4;
                    const float len = u(rng) < 0.4f ? 0.0f : (shared ? float(1 + int(u(rng) * 3)) * 0.5f : u(rng));
                    const float a = u(rng) < 0.15f ? 1.0f : u(rng);
                    const Flags f = (hard && u(rng) < 0.3f ? kHard : 0) | (matte && u(rng) < 0.1f ? kFlagMatte : 0);
                    s.push_back({z, z + len, a * u(rng), a * u(rng), a * u(rng), a, masks ? ms[int(u(rng) * 4)] : 0, f});
                }
                pixels.push_back(s);
            }
            return makeImage(20, 15, pixels);
        };
        const DeepImage src = image(), h = image();
        const double d = maxDifference(flatten(holdout(src, h)), viaMatte(src, h));
        // Exact to float rounding, except where an opaque volume piece shares a slot with a hard
        // surface: stored alphas stop at the largest float below 1 there.
        EXPECT_LT(d, 1e-3) << "variant " << variant;
    }
}
