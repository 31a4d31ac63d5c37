// HoldoutMethod::AtFront: each src sample scaled whole by the holdout's transmittance at its
// front, per subpixel group. Analytic cases, and agreement with the exact holdout where the
// exact one cuts nothing (points at distinct depths).
#include "deep_builder.h"

#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/holdout.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace deep;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

constexpr Flags kHard = kFlagHardSurface;

DeepImage atFront(const DeepImage& src, const DeepImage& mask) {
    HoldoutOptions o;
    o.method = HoldoutMethod::AtFront;
    return holdout(src, mask, o);
}

float value(const DeepImage& img, const char* ch, std::size_t i) {
    return img.channelData(img.findChannel(ch))[i];
}

} // namespace

TEST(HoldoutAtFront, HalfTransparentHoldoutInFrontHalvesTheSample) {
    const DeepImage out =
        atFront(makePixel({{2, 3, 1, 0.5f, 0, 1, 0, kHard}}), makePixel({{1, 1, 0, 0, 0, 0.5f}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_EQ(value(out, "A", 0), 0.5f);
    EXPECT_EQ(value(out, "R", 0), 0.5f);
    EXPECT_EQ(value(out, "G", 0), 0.25f);
    EXPECT_EQ(out.zFront()[0], 2.0f); // not cut
    EXPECT_EQ(out.zBack()[0], 3.0f);
    EXPECT_EQ(out.flags()[0], kHard);
}

TEST(HoldoutAtFront, HoldoutBehindOrAtTheFrontLeavesTheSampleBitExact) {
    const DeepImage src =
        makePixel({{0.5f, 4, 0.1f, 0.1f, 0.1f, 0.2f}, {1, 1, 0.3f, 0.2f, 0.1f, 0.6f}});
    // A holdout inside the first sample's range and at the second's depth: in front of neither
    // sample's front, so neither changes (the approximation's blind spot).
    const DeepImage out = atFront(src, makePixel({{1, 1, 0, 0, 0, 1}, {3, 3, 0, 0, 0, 1}}));
    ASSERT_EQ(out.sampleCount(), 2u);
    for (const char* ch : {"R", "G", "B", "A"})
        for (std::size_t i = 0; i < 2; ++i)
            EXPECT_EQ(value(out, ch, i), value(src, ch, i)) << ch << i;
}

TEST(HoldoutAtFront, StraddlingHoldoutsAttenuateByThePartInFront) {
    // A volume of alpha 0.75 over [1, 3]: at depth 2, transmittance 0.25^(1/2) = 0.5.
    DeepImage out =
        atFront(makePixel({{2, 2, 0.8f, 0, 0, 0.8f}}), makePixel({{1, 3, 0, 0, 0, 0.75f}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 0.4f, 1e-7);
    // A hard surface of alpha 0.5 over [1, 3]: linear, 1 - 0.5 * 1/2 = 0.75.
    out = atFront(makePixel({{2, 2, 0.8f, 0, 0, 0.8f}}),
                  makePixel({{1, 3, 0, 0, 0, 0.5f, 0, kHard}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 0.6f, 1e-7);
    // Both, and an opaque point in front of only the second src sample, which is dropped.
    out = atFront(
        makePixel({{2, 2, 0.8f, 0, 0, 0.8f}, {6, 7, 0.5f, 0, 0, 0.5f}}),
        makePixel({{1, 3, 0, 0, 0, 0.75f}, {1, 3, 0, 0, 0, 0.5f, 0, kHard}, {5, 5, 0, 0, 0, 1}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 0.8 * 0.5 * 0.75, 1e-7);
}

TEST(HoldoutAtFront, MaskedHoldoutSplitsTheSampleByItsGroups) {
    const DeepImage src = makePixel({{2, 2, 0.6f, 0, 0, 0.6f}});
    // Opaque on the left half: only the right half remains, untouched.
    DeepImage out = atFront(src, makePixel({{1, 1, 0, 0, 0, 1, kMaskLeftHalf, kHard}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_EQ(out.masks()[0], kMaskRightHalf);
    EXPECT_EQ(value(out, "A", 0), 0.6f);
    // Half transparent on the left half, and a point of the same alpha on the top half behind
    // the sample: two samples, the left scaled, the right copied; the top half's group, having
    // the same transmittance, shares their samples.
    out = atFront(src, makePixel({{1, 1, 0, 0, 0, 0.5f, kMaskLeftHalf},
                                  {3, 3, 0, 0, 0, 0.5f, kMaskTopHalf}}));
    ASSERT_EQ(out.sampleCount(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        const bool left = out.masks()[i] == kMaskLeftHalf;
        EXPECT_TRUE(left || out.masks()[i] == kMaskRightHalf) << std::hex << out.masks()[i];
        EXPECT_NEAR(value(out, "A", i), left ? 0.3f : 0.6f, 1e-7);
    }
}

TEST(HoldoutAtFront, AgreesWithTheExactHoldoutWhereNothingStraddles) {
    // Points at distinct depths in both images: the exact holdout cuts nothing, and the
    // transmittance at a point is all the holdout absorbs in front of it.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const Mask masks[] = {0, kMaskLeftHalf, kMaskTopHalf, 0x00FF00FF00FF00FFULL};
    std::vector<std::vector<S>> srcPixels, maskPixels;
    for (int p = 0; p < 64; ++p) {
        std::vector<S> s, h;
        for (int k = 0; k < 6; ++k) {
            const float z = float(p * 100 + k * 2) + 0.5f, a = u(rng);
            (k % 2 ? h : s)
                .push_back({z, z, a * u(rng), a * u(rng), a * u(rng), a, masks[int(u(rng) * 4)],
                            u(rng) < 0.5f ? kHard : 0});
        }
        srcPixels.push_back(s);
        maskPixels.push_back(h);
    }
    const DeepImage src = makeImage(8, 8, srcPixels), mask = makeImage(8, 8, maskPixels);
    const FlatImage exact = flatten(holdout(src, mask)), approx = flatten(atFront(src, mask));
    double worst = 0.0, total = 0.0;
    for (int c = 0; c < exact.channelCount(); ++c) {
        if (exact.channelNames()[std::size_t(c)] == "Z") continue;
        const int ca = approx.findChannel(exact.channelNames()[std::size_t(c)]);
        for (std::size_t i = 0; i < exact.pixelCount(); ++i) {
            worst = std::max(worst, double(std::fabs(exact.plane(c)[i] - approx.plane(ca)[i])));
            total += exact.plane(c)[i];
        }
    }
    EXPECT_GT(total, 10.0);
    EXPECT_LT(worst, 2e-6);
}

TEST(HoldoutAtFront, KeepsHalfChannelsAndNeverAddsDepthRanges) {
    DeepImage src = makePixel({{1, 2, 0.5f, 0, 0, 0.5f}, {3, 5, 0.5f, 0, 0, 0.5f}});
    std::vector<Channel> channels = src.channels();
    const DeepImage h = makePixel({{1.5f, 4, 0, 0, 0, 0.5f}});
    HoldoutOptions o;
    o.method = HoldoutMethod::AtFront;
    const DeepImage out = holdout(src, h, o);
    ASSERT_EQ(out.channels().size(), channels.size());
    for (std::size_t c = 0; c < channels.size(); ++c)
        EXPECT_EQ(out.channels()[c].type, channels[c].type);
    ASSERT_EQ(out.sampleCount(), 2u);
    EXPECT_EQ(out.zBack()[0], 2.0f);
    EXPECT_EQ(out.zFront()[1], 3.0f);
    EXPECT_EQ(value(out, "A", 0), 0.5f);
    // At 3, the holdout's [1.5, 4] volume is 3/5 in front: 0.5^(0.6).
    EXPECT_NEAR(value(out, "A", 1), 0.5 * std::pow(0.5, 0.6), 1e-7);
    // The exact holdout cuts the second sample at 4 and writes FLOAT.
    EXPECT_GT(holdout(src, h).sampleCount(), 2u);
}

namespace {

DeepImage averaged(const DeepImage& src, const DeepImage& mask) {
    HoldoutOptions o;
    o.method = HoldoutMethod::Averaged;
    return holdout(src, mask, o);
}

} // namespace

TEST(HoldoutAveraged, AHoldoutInsideASampleAttenuatesThePartBehindIt) {
    // A volume of alpha 0.9 over [0, 10] behind an opaque point at 5: what is left is the part
    // in front, 1 - 0.1^(1/2), as the exact holdout's first piece.
    DeepImage out =
        averaged(makePixel({{0, 10, 0.9f, 0, 0, 0.9f}}), makePixel({{5, 5, 0, 0, 0, 1}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 1.0 - std::sqrt(0.1), 1e-6);
    EXPECT_NEAR(value(out, "R", 0), 1.0 - std::sqrt(0.1), 1e-6); // colour per alpha kept
    EXPECT_EQ(out.zFront()[0], 0.0f);
    EXPECT_EQ(out.zBack()[0], 10.0f);
    // A hard surface of alpha 0.8 over [0, 2] absorbs uniformly: half of it is in front of 1.
    out =
        averaged(makePixel({{0, 2, 0.8f, 0, 0, 0.8f, 0, kHard}}), makePixel({{1, 1, 0, 0, 0, 1}}));
    ASSERT_EQ(out.sampleCount(), 1u);
    EXPECT_NEAR(value(out, "A", 0), 0.4, 1e-6);
    // AtFront sees neither holdout (both lie behind the fronts).
    EXPECT_EQ(
        value(atFront(makePixel({{0, 10, 0.9f, 0, 0, 0.9f}}), makePixel({{5, 5, 0, 0, 0, 1}})), "A",
              0),
        0.9f);
}

TEST(HoldoutAveraged, AgreesWithTheExactHoldoutForALoneVolumeAmongVolumeHoldouts) {
    // One src volume a pixel, volume holdouts overlapping it and each other: the transmittance
    // between the holdout's boundaries is exactly exponential, so the average is exact.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<std::vector<S>> srcPixels, maskPixels;
    for (int p = 0; p < 64; ++p) {
        const float z = 1 + 4 * u(rng), a = 0.1f + 0.85f * u(rng);
        srcPixels.push_back({{z, z + 1 + 4 * u(rng), a * u(rng), a * u(rng), a * u(rng), a}});
        std::vector<S> h;
        for (int k = 0; k < 5; ++k) {
            const float f = 10 * u(rng);
            h.push_back({f, f + 3 * u(rng), 0, 0, 0, 0.9f * u(rng)});
        }
        maskPixels.push_back(h);
    }
    const DeepImage src = makeImage(8, 8, srcPixels), mask = makeImage(8, 8, maskPixels);
    const DeepImage out = averaged(src, mask);
    EXPECT_LE(out.sampleCount(), src.sampleCount());
    const FlatImage exact = flatten(holdout(src, mask)), approx = flatten(out),
                    front = flatten(atFront(src, mask));
    double worst = 0.0, worstFront = 0.0;
    for (const char* ch : {"R", "G", "B", "A"}) {
        const int ce = exact.findChannel(ch), ca = approx.findChannel(ch),
                  cf = front.findChannel(ch);
        for (std::size_t i = 0; i < exact.pixelCount(); ++i) {
            worst = std::max(worst, double(std::fabs(exact.plane(ce)[i] - approx.plane(ca)[i])));
            worstFront =
                std::max(worstFront, double(std::fabs(exact.plane(ce)[i] - front.plane(cf)[i])));
        }
    }
    EXPECT_LT(worst, 2e-6);
    EXPECT_GT(worstFront, 0.05); // the front's transmittance misses what lies inside the range
}

TEST(HoldoutAveraged, TableSweepMatchesTheDirectTransmittance) {
    // Mixed holdouts (points, volumes, hard ramps, an opaque volume, masks): the averaged method
    // on point src samples reads the swept table, AtFront evaluates directly; they must agree
    // except across a straddling hard ramp (interpolated exponentially by the table), so none here.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const Mask masks[] = {0, kMaskLeftHalf, kMaskTopHalf};
    std::vector<std::vector<S>> srcPixels, maskPixels;
    for (int p = 0; p < 64; ++p) {
        std::vector<S> s, h;
        for (int k = 0; k < 6; ++k) {
            const float z = 20 * u(rng), a = u(rng);
            s.push_back({z, z, a * u(rng), a * u(rng), a * u(rng), a, masks[int(u(rng) * 3)]});
        }
        for (int k = 0; k < 6; ++k) {
            const float f = 20 * u(rng), len = u(rng) < 0.3f ? 0.0f : 6 * u(rng);
            h.push_back({f, f + len, 0, 0, 0, k == 5 && p % 4 == 0 ? 1.0f : u(rng),
                         masks[int(u(rng) * 3)], len == 0.0f && u(rng) < 0.5f ? kHard : 0});
        }
        srcPixels.push_back(s);
        maskPixels.push_back(h);
    }
    const DeepImage src = makeImage(8, 8, srcPixels), mask = makeImage(8, 8, maskPixels);
    const FlatImage a = flatten(averaged(src, mask)), f = flatten(atFront(src, mask));
    double worst = 0.0, total = 0.0;
    for (const char* ch : {"R", "G", "B", "A"}) {
        const int ca = a.findChannel(ch), cf = f.findChannel(ch);
        for (std::size_t i = 0; i < a.pixelCount(); ++i) {
            worst = std::max(worst, double(std::fabs(a.plane(ca)[i] - f.plane(cf)[i])));
            total += a.plane(ca)[i];
        }
    }
    EXPECT_GT(total, 10.0);
    EXPECT_LT(worst, 1e-6);
}

TEST(HoldoutApproximations, APixelOverTheWorkLimitsIsRefusedNamingIt) {
    const DeepImage src =
        makeImage(2, 1, {{}, {{1, 2, 0.5f, 0, 0, 0.5f}, {2, 3, 0.5f, 0, 0, 0.5f}}});
    const DeepImage mask = makeImage(2, 1, {{}, {{0, 0, 0, 0, 0, 0.5f, kMaskLeftHalf}}});
    for (HoldoutMethod m : {HoldoutMethod::AtFront, HoldoutMethod::Averaged}) {
        HoldoutOptions o;
        o.method = m;
        EXPECT_EQ(holdout(src, mask, o).sampleCount(), 4u); // two groups, two factors each
        o.limits.maxPiecesPerPixel = 3;                     // 2 samples times 2 groups
        try {
            holdout(src, mask, o);
            ADD_FAILURE() << "no error";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("holdout: pixel (1, 0): 3 samples overlap"),
                      std::string::npos)
                << e.what();
        }
        o.limits.maxPiecesPerPixel = 0;
        o.limits.maxStepsPerPixel = 3; // 2 samples times 2 groups times 1 holdout sample
        EXPECT_THROW(holdout(src, mask, o), Error);
    }
}
