#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/recolor.h>

#include "compare.h"
#include "deep_builder.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace deep;
using deeptest::box;
using deeptest::channel;
using deeptest::makePixel;

namespace {

std::vector<Channel> rgba() {
    return {channel("R"), channel("G"), channel("B"), channel("A")};
}

FlatImage flat(const DeepImage& image) {
    FlattenOptions o;
    o.depth = false;
    return flatten(image, o);
}

// A beauty over `window` with random premultiplied RGBA (alpha from `alphaOf` or random).
FlatImage randomBeauty(const Box2i& window, unsigned seed, const FlatImage* alphaOf = nullptr) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    FlatImage b(window, window, {"R", "G", "B", "A"});
    for (std::size_t p = 0; p < b.pixelCount(); ++p) {
        const float a = alphaOf ? alphaOf->plane(3)[p] : u(rng);
        b.plane(3)[p] = a;
        for (int c = 0; c < 3; ++c) b.plane(c)[p] = a * u(rng);
    }
    return b;
}

} // namespace

TEST(Recolor, AlphaDistributionGivesEverySampleTheBeautysColor) {
    const DeepImage deep = makePixel({{1, 1, 0.5f, 0, 0, 0.5f}, {2, 2, 0, 0, 0.5f, 0.5f}});
    FlatImage beauty(deep.dataWindow(), deep.dataWindow(), {"R", "G", "B", "A"});
    beauty.at(0, 0, 0) = 0.3f, beauty.at(1, 0, 0) = 0.15f, beauty.at(2, 0, 0) = 0.6f,
                    beauty.at(3, 0, 0) = 0.75f;
    const DeepImage out = recolor(deep, beauty);
    // Flattened alpha 0.75; unpremultiplied beauty (0.4, 0.2, 0.8) times each sample's alpha 0.5.
    for (std::size_t k = 0; k < 2; ++k) {
        EXPECT_FLOAT_EQ(out.channelData(0)[k], 0.2f);
        EXPECT_FLOAT_EQ(out.channelData(1)[k], 0.1f);
        EXPECT_FLOAT_EQ(out.channelData(2)[k], 0.4f);
        EXPECT_EQ(out.channelData(3)[k], 0.5f); // alpha untouched
    }
    const FlatImage f = flat(out);
    EXPECT_NEAR(f.at(0, 0, 0), 0.3, 1e-7);
    EXPECT_NEAR(f.at(2, 0, 0), 0.6, 1e-7);
    EXPECT_EQ(f.at(3, 0, 0), 0.75f);
}

TEST(Recolor, FlattenOfTheResultIsTheBeautyWithMasksOverlapsAndMattes) {
    const DeepImage deep = deeptest::randomImage(box(0, 0, 23, 17), rgba(), 8);
    const FlatImage before = flat(deep);
    const FlatImage beauty = randomBeauty(deep.dataWindow(), 3);
    for (RecolorDistribution d : {RecolorDistribution::Alpha, RecolorDistribution::Color}) {
        RecolorOptions o;
        o.distribution = d;
        const DeepImage out = recolor(deep, beauty, o);
        const FlatImage f = flat(out);
        int checked = 0;
        for (std::size_t p = 0; p < f.pixelCount(); ++p) {
            EXPECT_EQ(f.plane(3)[p], before.plane(3)[p]) << p; // alphas are not touched
            if (before.plane(3)[p] < 1e-6f) continue;
            ++checked;
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(f.plane(c)[p], beauty.plane(c)[p], 2e-6) << p << " " << c;
        }
        EXPECT_GT(checked, 200);
        // Masks, flags, depths and sample counts are kept.
        EXPECT_EQ(out.offsets(), deep.offsets());
        for (std::size_t k = 0; k < deep.sampleCount(); ++k) {
            EXPECT_EQ(out.masks()[k], deep.masks()[k]);
            EXPECT_EQ(out.flags()[k], deep.flags()[k]);
            EXPECT_EQ(out.zFront()[k], deep.zFront()[k]);
        }
    }
}

TEST(Recolor, WithItsOwnFlattenNothingChanges) {
    const DeepImage deep = deeptest::randomImage(box(0, 0, 23, 17), rgba(), 13);
    const FlatImage own = flat(deep);
    for (bool target : {false, true}) {
        RecolorOptions byColor;
        byColor.distribution = RecolorDistribution::Color;
        byColor.targetAlpha = target;
        const DeepImage same = recolor(deep, own, byColor);
        for (int c = 0; c < 4; ++c)
            for (std::size_t k = 0; k < deep.sampleCount(); ++k)
                EXPECT_NEAR(same.channelData(c)[k], deep.channelData(c)[k],
                            1e-5 * (1 + std::fabs(deep.channelData(c)[k])))
                    << c << " " << k;
        // Sharing by alpha keeps the picture, and every sample of a one-colour pixel.
        RecolorOptions byAlpha;
        byAlpha.targetAlpha = target;
        const DeepImage shared = recolor(deep, own, byAlpha);
        const FlatImage f = flat(shared);
        for (int c = 0; c < 4; ++c)
            for (std::size_t p = 0; p < f.pixelCount(); ++p)
                EXPECT_NEAR(f.plane(c)[p], own.plane(c)[p], 2e-6) << c << " " << p;
    }
    const DeepImage one =
        deeptest::buildImage(box(0, 0, 1, 0), rgba(),
                             {{0, 0, 1, 1, kMaskLeftHalf, 1, {0.1, 0.2, 0.3, 0.4}},
                              {0, 0, 2, 3, 0, 0, {0.05, 0.1, 0.15, 0.2}},
                              {1, 0, 1, 1, 0, 0, {0.3, 0.2, 0.1, 0.5}}});
    const DeepImage same = recolor(one, flat(one));
    for (int c = 0; c < 4; ++c)
        for (std::size_t k = 0; k < 3; ++k)
            EXPECT_NEAR(same.channelData(c)[k], one.channelData(c)[k], 1e-7);
}

TEST(Recolor, TargetAlphaRescalesSampleAlphas) {
    const DeepImage deep = deeptest::randomImage(box(0, 0, 23, 17), rgba(), 21);
    const FlatImage before = flat(deep);
    const FlatImage beauty = randomBeauty(deep.dataWindow(), 4);
    RecolorOptions o;
    o.targetAlpha = true;
    RecolorStats stats;
    const DeepImage out = recolor(deep, beauty, o, &stats);
    const FlatImage f = flat(out);
    std::size_t met = 0, more = 0, less = 0;
    for (std::size_t p = 0; p < f.pixelCount(); ++p) {
        if (std::fabs(f.plane(3)[p] - beauty.plane(3)[p]) < 1e-6f) {
            ++met;
            more += beauty.plane(3)[p] > before.plane(3)[p];
            less += beauty.plane(3)[p] < before.plane(3)[p];
            if (f.plane(3)[p] > 1e-4f)
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(f.plane(c)[p], beauty.plane(c)[p], 5e-6) << p;
        }
    }
    // Every pixel whose target was not met is reported (they are pixels whose samples cannot
    // hold that much alpha: uncovered subpixels, mattes in front).
    EXPECT_EQ(met + stats.unreachedAlpha, f.pixelCount());
    EXPECT_GT(more, 50u);
    EXPECT_GT(less, 50u);
    // Alphas stay in [0, 1].
    for (std::size_t k = 0; k < out.sampleCount(); ++k) {
        EXPECT_GE(out.channelData(3)[k], 0.0f);
        EXPECT_LE(out.channelData(3)[k], 1.0f);
    }
}

TEST(Recolor, TargetAlphaOnAnOpaqueSurfaceAndUncoveredSubpixels) {
    const DeepImage deep = makePixel({{1, 1, 0.5f, 0, 0, 1, kMaskLeftHalf, kFlagHardSurface}});
    FlatImage beauty(deep.dataWindow(), deep.dataWindow(), {"R", "A"});
    beauty.at(0, 0, 0) = 0.1f, beauty.at(1, 0, 0) = 0.2f;
    RecolorOptions o;
    o.targetAlpha = true;
    const DeepImage less = recolor(deep, beauty, o);
    EXPECT_NEAR(less.channelData(3)[0], 0.4f, 1e-6); // half the pixel at 0.4 = 0.2
    EXPECT_NEAR(less.channelData(0)[0], 0.2f, 1e-6); // R = 0.1 / 0.2 * 0.4
    EXPECT_NEAR(less.channelData(1)[0], 0.0f, 1e-7);
    // 0.8 cannot be reached by a sample covering half the pixel.
    beauty.at(1, 0, 0) = 0.8f;
    RecolorStats stats;
    const DeepImage more = recolor(deep, beauty, o, &stats);
    EXPECT_EQ(stats.unreachedAlpha, 1u);
    EXPECT_EQ(more.channelData(3)[0], 1.0f);
}

TEST(Recolor, AddsTheBeautysColorChannelsToAnAlphaOnlyImage) {
    const DeepImage deep = deeptest::buildImage(
        box(0, 0, 1, 0), {channel("A", ChannelType::Half)},
        {{0, 0, 1, 1, 0, 0, {0.5}}, {0, 0, 2, 2, 0, 0, {1}}, {1, 0, 1, 1, 0, 0, {0.5}}});
    FlatImage beauty(box(0, 0, 0, 0), box(0, 0, 0, 0), {"R", "G", "B", "A", "Z"});
    for (int c = 0; c < 3; ++c) beauty.at(c, 0, 0) = 0.25f * float(c + 1);
    beauty.at(3, 0, 0) = 1.0f;
    beauty.at(4, 0, 0) = 7.0f;
    RecolorStats stats;
    const DeepImage out = recolor(deep, beauty, {}, &stats);
    ASSERT_EQ(out.channelCount(), 4); // A, R, G, B: no Z channel
    EXPECT_EQ(out.channels()[0].type, ChannelType::Half);
    EXPECT_EQ(out.channels()[1].name, "R");
    EXPECT_EQ(out.channels()[1].type, ChannelType::Float);
    EXPECT_EQ(out.channels()[1].alpha, 0);
    EXPECT_FLOAT_EQ(out.channelData(1)[0], 0.125f);
    EXPECT_FLOAT_EQ(out.channelData(3)[1], 0.75f);
    // Pixel (1, 0) is outside the beauty: transparent black there.
    ASSERT_EQ(out.sampleCount(), 3u);
    EXPECT_EQ(out.channelData(1)[2], 0.0f);
    EXPECT_EQ(stats.lostPixels, 0u);
    const FlatImage f = flat(out);
    EXPECT_NEAR(f.at(f.findChannel("B"), 0, 0), 0.75, 1e-7);
}

TEST(Recolor, LostColorAndErrors) {
    const DeepImage deep =
        deeptest::buildImage(box(0, 0, 1, 0), rgba(), {{0, 0, 1, 1, 0, 0, {0.1, 0, 0, 0.5}}});
    FlatImage beauty(deep.dataWindow(), deep.dataWindow(), {"R"});
    beauty.at(0, 1, 0) = 0.5f; // a pixel without samples
    RecolorStats stats;
    recolor(deep, beauty, {}, &stats);
    EXPECT_EQ(stats.lostPixels, 1u);
    const DeepImage noAlpha =
        deeptest::buildImage(box(0, 0, 0, 0), {channel("R")}, {{0, 0, 1, 1, 0, 0, {0.1}}});
    EXPECT_THROW(recolor(noAlpha, beauty), Error);
}

TEST(Recolor, SameBitsForAnyThreadCount) {
    const DeepImage deep = deeptest::randomImage(box(0, 0, 40, 30), rgba(), 2);
    const FlatImage beauty = randomBeauty(deep.dataWindow(), 9);
    RecolorOptions one, two;
    one.targetAlpha = two.targetAlpha = true;
    one.threads = 1;
    two.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(recolor(deep, beauty, one), recolor(deep, beauty, two)), "");
}
