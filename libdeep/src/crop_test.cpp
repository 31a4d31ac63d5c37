#include <deep/crop.h>
#include <deep/deep_state.h>
#include <deep/error.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace deep;
using deeptest::box;
using deeptest::buildImage;
using deeptest::channel;
using deeptest::sampleAt;

namespace {

std::vector<Channel> rgbaId() {
    return {channel("R"), channel("A"), channel("id", ChannelType::Uint)};
}

// One sample at (0,0) over [zf, zb] with alpha a and R = r.
DeepImage oneSample(float zf, float zb, double a, double r, Flags flags = 0,
                    Mask mask = kMaskLeftHalf) {
    return buildImage(box(0, 0, 0, 0), rgbaId(), {{0, 0, zf, zb, mask, flags, {r, a, 7}}});
}

} // namespace

TEST(CropBox, KeepsTheInsidePixelsBitForBit) {
    const DeepImage image = deeptest::randomImage(box(-2, 3, 5, 9), rgbaId(), 11);
    const Box2i cut = box(0, 4, 3, 12);
    const DeepImage out = cropBox(image, cut);
    EXPECT_EQ(out.dataWindow(), box(0, 4, 3, 9));
    EXPECT_EQ(out.displayWindow(), image.displayWindow());
    std::size_t total = 0;
    for (int y = 4; y <= 9; ++y)
        for (int x = 0; x <= 3; ++x) {
            ASSERT_EQ(out.sampleCount(x, y), image.sampleCount(x, y));
            total += image.sampleCount(x, y);
            for (std::uint32_t k = 0; k < image.sampleCount(x, y); ++k) {
                const std::size_t i = image.samples(x, y).begin + k,
                                  j = out.samples(x, y).begin + k;
                EXPECT_EQ(out.masks()[j], image.masks()[i]);
                EXPECT_EQ(out.flags()[j], image.flags()[i]);
                EXPECT_EQ(out.zFront()[j], image.zFront()[i]);
                EXPECT_EQ(out.zBack()[j], image.zBack()[i]);
                EXPECT_EQ(out.uintData(2)[j], image.uintData(2)[i]);
                EXPECT_EQ(std::memcmp(&out.channelData(0)[j], &image.channelData(0)[i], 4), 0);
            }
        }
    EXPECT_EQ(out.sampleCount(), total);
    EXPECT_LT(total, image.sampleCount());
}

TEST(CropBox, ABoxAroundEverythingChangesNothing) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 6, 4), rgbaId(), 3);
    EXPECT_EQ(deeptest::bitDifference(cropBox(image, box(-10, -10, 100, 100)), image), "");
}

TEST(CropBox, ABoxOutsideIsAnError) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 6, 4), rgbaId(), 3);
    EXPECT_THROW(cropBox(image, box(7, 0, 9, 4)), Error);
}

TEST(CropBox, SameBitsForAnyThreadCount) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 63, 40), rgbaId(), 5);
    EXPECT_EQ(deeptest::bitDifference(cropBox(image, box(3, 2, 50, 37), {1, {}}),
                                      cropBox(image, box(3, 2, 50, 37), {2, {}})),
              "");
}

TEST(CropDepth, PointSamplesInclusiveInsideExclusiveOutside) {
    const DeepImage image = buildImage(box(0, 0, 0, 0), rgbaId(),
                                       {{0, 0, 1, 1, 0, 0, {.1, .5, 1}},
                                        {0, 0, 2, 2, 0, 0, {.2, .5, 2}},
                                        {0, 0, 3, 3, 0, 0, {.3, .5, 3}},
                                        {0, 0, 4, 4, 0, 0, {.4, .5, 4}}});
    const DeepImage in = cropDepth(image, 2, 3);
    ASSERT_EQ(in.sampleCount(0, 0), 2u);
    EXPECT_EQ(sampleAt(in, 0, 0, 0).values[2], 2);
    EXPECT_EQ(sampleAt(in, 0, 0, 1).values[2], 3);
    const DeepImage out = cropDepth(image, 2, 3, {true});
    ASSERT_EQ(out.sampleCount(0, 0), 2u);
    EXPECT_EQ(sampleAt(out, 0, 0, 0).values[2], 1);
    EXPECT_EQ(sampleAt(out, 0, 0, 1).values[2], 4);
}

TEST(CropDepth, VolumeSplitAtTheBoundaryLog) {
    const DeepImage out = cropDepth(oneSample(0, 2, 0.5, 0.4, 0), 1, 5);
    ASSERT_EQ(out.sampleCount(0, 0), 1u);
    const auto s = sampleAt(out, 0, 0, 0);
    EXPECT_EQ(s.zf, 1.0f);
    EXPECT_EQ(s.zb, 2.0f);
    EXPECT_FLOAT_EQ(float(s.values[1]), float(1 - std::sqrt(0.5)));
    EXPECT_FLOAT_EQ(float(s.values[0]), float(0.4 * (1 - std::sqrt(0.5)) / 0.5));
    EXPECT_EQ(s.values[2], 7);
    EXPECT_EQ(s.mask, kMaskLeftHalf);
    EXPECT_EQ(s.flags, 0u);
}

TEST(CropDepth, VolumeSplitAtTheBoundaryLinear) {
    const DeepImage out = cropDepth(oneSample(0, 2, 0.5, 0.4, kFlagHardSurface | kFlagMatte), 1, 5);
    ASSERT_EQ(out.sampleCount(0, 0), 1u);
    const auto s = sampleAt(out, 0, 0, 0);
    // The un-under extraction: (0.5 - 0.25) / (1 - 0.25).
    EXPECT_FLOAT_EQ(float(s.values[1]), float(1.0 / 3.0));
    EXPECT_FLOAT_EQ(float(s.values[0]), float(0.4 * 0.5 / 0.75));
    EXPECT_EQ(s.flags, kFlagHardSurface | kFlagMatte);
    // The front part alone: a linear ramp.
    const auto f = sampleAt(cropDepth(oneSample(0, 2, 0.5, 0.4, kFlagHardSurface), -1, 1), 0, 0, 0);
    EXPECT_EQ(f.zf, 0.0f);
    EXPECT_EQ(f.zb, 1.0f);
    EXPECT_FLOAT_EQ(float(f.values[1]), 0.25f);
    EXPECT_FLOAT_EQ(float(f.values[0]), 0.2f);
}

TEST(CropDepth, OutsideKeepsBothEndsOfAStraddlingVolume) {
    const DeepImage out = cropDepth(oneSample(0, 4, 0.75, 0.6, 0, kMaskFull), 1, 3, {true});
    ASSERT_EQ(out.sampleCount(0, 0), 2u);
    const auto front = sampleAt(out, 0, 0, 0), back = sampleAt(out, 0, 0, 1);
    EXPECT_EQ(front.zf, 0.0f);
    EXPECT_EQ(front.zb, 1.0f);
    EXPECT_EQ(back.zf, 3.0f);
    EXPECT_EQ(back.zb, 4.0f);
    const double quarter = 1 - std::pow(0.25, 0.25);
    EXPECT_FLOAT_EQ(float(front.values[1]), float(quarter));
    EXPECT_FLOAT_EQ(float(back.values[1]), float(quarter));
    EXPECT_FLOAT_EQ(float(back.values[0]), float(0.6 * quarter / 0.75));
    EXPECT_EQ(front.mask, kMaskFull);
    EXPECT_EQ(back.mask, kMaskFull);
}

TEST(CropDepth, InsideAndOutsidePartsCompositeBackToTheSample) {
    for (Flags flags : {Flags(0), kFlagHardSurface}) {
        const DeepImage image = oneSample(0, 4, 0.8, 0.5, flags);
        const DeepImage in = cropDepth(image, 1.5, 2.5), out = cropDepth(image, 1.5, 2.5, {true});
        ASSERT_EQ(in.sampleCount(0, 0), 1u);
        ASSERT_EQ(out.sampleCount(0, 0), 2u);
        const auto parts = {sampleAt(out, 0, 0, 0), sampleAt(in, 0, 0, 0), sampleAt(out, 0, 0, 1)};
        double alpha = 0, color = 0;
        for (const auto& p : parts) {
            color += (1 - alpha) * p.values[0];
            alpha += (1 - alpha) * p.values[1];
        }
        EXPECT_NEAR(alpha, 0.8, 1e-6) << flags;
        EXPECT_NEAR(color, 0.5, 1e-6) << flags;
    }
}

TEST(CropDepth, TouchingIsNotInside) {
    const DeepImage image = oneSample(0, 1, 0.5, 0.4);
    EXPECT_EQ(cropDepth(image, 1, 2).sampleCount(), 0u);
    EXPECT_EQ(deeptest::bitDifference(cropDepth(image, 1, 2, {true}), image), "");
    EXPECT_EQ(deeptest::bitDifference(cropDepth(image, -1, 1), image), "");
    EXPECT_EQ(cropDepth(image, -1, 1, {true}).sampleCount(), 0u);
}

TEST(CropDepth, WholeSamplesKeepEveryBit) {
    // A NaN-pattern mask and a signalling-NaN colour survive when nothing cuts the sample.
    DeepImage image = oneSample(1, 2, 0.5, 0.4, 3, 0x7fa5c9967fb30175ULL);
    const std::uint32_t snan = 0x7fa00001;
    std::memcpy(&image.channelData(0)[0], &snan, 4);
    const DeepImage out = cropDepth(image, 0, 10);
    EXPECT_EQ(deeptest::bitDifference(out, image), "");
}

TEST(CropDepth, PerChannelAlphaAndEmission) {
    const DeepImage image = buildImage(
        box(0, 0, 0, 0), {channel("R"), channel("AR"), channel("G"), channel("A"), channel("glow")},
        {{0, 0, 0, 2, 0, 0, {0.5, 0.75, 0.2, 0.5, 0.8}}});
    EXPECT_EQ(image.channels()[0].alpha, 1);
    EXPECT_EQ(image.channels()[4].alpha, 3); // "glow" pairs with A
    const auto s = sampleAt(cropDepth(image, 1, 2), 0, 0, 0);
    const double ar = 1 - std::sqrt(0.25), a = 1 - std::sqrt(0.5);
    EXPECT_FLOAT_EQ(float(s.values[1]), float(ar));
    EXPECT_FLOAT_EQ(float(s.values[0]), float(0.5 * ar / 0.75));
    EXPECT_FLOAT_EQ(float(s.values[3]), float(a));
    EXPECT_FLOAT_EQ(float(s.values[2]), float(0.2 * a / 0.5));
    // Without any alpha channel a colour channel is pure emission: it scales with depth.
    const DeepImage noAlpha =
        buildImage(box(0, 0, 0, 0), {channel("glow")}, {{0, 0, 0, 4, 0, 0, {0.8}}});
    EXPECT_FLOAT_EQ(float(sampleAt(cropDepth(noAlpha, 1, 2), 0, 0, 0).values[0]), 0.2f);
}

TEST(CropDepth, BadRangeIsAnError) {
    EXPECT_THROW(cropDepth(oneSample(0, 1, .5, .5), 2, 1), Error);
    EXPECT_THROW(cropDepth(oneSample(0, 1, .5, .5), NAN, 1), Error);
}

TEST(CropDepth, SameBitsForAnyThreadCount) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 63, 40), rgbaId(), 9);
    for (bool outside : {false, true})
        EXPECT_EQ(deeptest::bitDifference(cropDepth(image, 2.2f, 3.7f, {outside, 1}),
                                          cropDepth(image, 2.2f, 3.7f, {outside, 2})),
                  "");
}

TEST(CropDepth, InsidePlusOutsideCountsEverySample) {
    // A point sample lands on one side; a volume on one side or both.
    const DeepImage image = deeptest::randomImage(box(0, 0, 31, 31), rgbaId(), 21);
    const DeepImage in = cropDepth(image, 2.0f, 3.0f), out = cropDepth(image, 2.0f, 3.0f, {true});
    EXPECT_GE(in.sampleCount() + out.sampleCount(), image.sampleCount());
    std::size_t points = 0;
    for (std::size_t i = 0; i < image.sampleCount(); ++i)
        points += image.zFront()[i] == image.zBack()[i];
    std::size_t pointsKept = 0;
    for (const DeepImage* d : {&in, &out})
        for (std::size_t i = 0; i < d->sampleCount(); ++i)
            pointsKept += d->zFront()[i] == d->zBack()[i];
    EXPECT_EQ(pointsKept, points);
}

TEST(CropDepth, StateClaimStaysTrue) {
    DeepImage image =
        buildImage(box(0, 0, 0, 0), rgbaId(),
                   {{0, 0, 0, 10, 0, 0, {.1, .5, 1}}, {0, 0, 1, 3, 0, 0, {.1, .5, 2}}});
    image.setState(DeepState::Sorted);
    ASSERT_EQ(measureState(image).state, DeepState::Sorted);
    const DeepImage cut = cropDepth(image, 2, 100);
    EXPECT_EQ(measureState(cut).state, DeepState::Messy);
    EXPECT_EQ(cut.state(), DeepState::Messy);
    DeepImage tidy = buildImage(box(0, 0, 0, 0), rgbaId(),
                                {{0, 0, 0, 2, 0, 0, {.1, .5, 1}}, {0, 0, 3, 6, 0, 0, {.1, .5, 2}}});
    tidy.setState(DeepState::Tidy);
    for (bool outside : {false, true}) {
        const DeepImage t = cropDepth(tidy, 1, 4, {outside});
        EXPECT_EQ(t.state(), DeepState::Tidy);
        EXPECT_EQ(measureState(t).state, DeepState::Tidy);
    }
}
