#include <deep/deepen.h>
#include <deep/error.h>
#include <deep/flatten.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace deep;

namespace {

const Box2i kWindow(Imath::V2i(-1, 2), Imath::V2i(2, 3)); // 4 x 2
const float kInf = std::numeric_limits<float>::infinity();

// A flat image over kWindow with the given channels; values[c][p] row by row.
FlatImage makeFlat(const std::vector<std::string>& names,
                   const std::vector<std::vector<float>>& values) {
    FlatImage f(kWindow, Box2i(Imath::V2i(-5, -5), Imath::V2i(9, 9)), names);
    for (std::size_t c = 0; c < names.size(); ++c)
        for (std::size_t p = 0; p < f.pixelCount(); ++p) f.plane(int(c))[p] = values[c][p];
    return f;
}

} // namespace

TEST(Deepen, OneSamplePerPixelWithTheZChannel) {
    const FlatImage flat = makeFlat({"R", "G", "A", "Z"}, {{0.5f, 0, 0, 0.2f, 1, 1, 1, 1},
                                                           {0.25f, 0, 0, 0, 1, 1, 1, 1},
                                                           {0.5f, 0, 0, 0, 1, 1, 1, 1},
                                                           {3, 4, kInf, 7, 1, 2, 3, 4}});
    DeepenStats stats;
    const DeepImage d = deepen(flat, {}, &stats);
    EXPECT_EQ(d.dataWindow(), flat.dataWindow());
    EXPECT_EQ(d.displayWindow(), flat.displayWindow());
    ASSERT_EQ(d.channelCount(), 3);
    EXPECT_EQ(d.channels()[0].name, "R");
    EXPECT_EQ(d.channels()[2].role, ChannelRole::Alpha);
    EXPECT_EQ(d.channels()[0].alpha, 2);
    // Pixels 1 and 2 are all zero: no sample, whatever their depth.
    EXPECT_EQ(d.sampleCount(-1, 2), 1u);
    EXPECT_EQ(d.sampleCount(0, 2), 0u);
    EXPECT_EQ(d.sampleCount(1, 2), 0u);
    EXPECT_EQ(d.sampleCount(2, 2), 1u); // alpha 0, colour 0.2: pure emission stays
    EXPECT_EQ(stats.samples, 6u);
    EXPECT_EQ(stats.emptyPixels, 2u);
    const std::size_t k = d.samples(-1, 2).begin;
    EXPECT_EQ(d.zFront()[k], 3.0f);
    EXPECT_EQ(d.zBack()[k], 3.0f);
    EXPECT_EQ(d.channelData(0)[k], 0.5f);
    EXPECT_EQ(d.channelData(1)[k], 0.25f);
    EXPECT_EQ(d.channelData(2)[k], 0.5f);
    EXPECT_EQ(d.masks()[k], kMaskEmpty);
    EXPECT_EQ(d.flags()[k], kFlagsNone);
    EXPECT_FALSE(d.hasMasks());
    EXPECT_EQ(d.state(), DeepState::Tidy);
}

TEST(Deepen, ConstantDepthUnpremultipliedMaskAndFlags) {
    const FlatImage flat = makeFlat(
        {"R", "A", "Z"},
        {{0.5f, 1, 0, 0, 0, 0, 0, 0}, {0.5f, 0.5f, 0, 0, 0, 0, 0, 0}, {9, 9, 9, 9, 9, 9, 9, 9}});
    DeepenOptions o;
    o.constantDepth = true;
    o.depth = 2.5f;
    o.premultiplied = false;
    o.fullMask = true;
    o.hardSurface = true;
    const DeepImage d = deepen(flat, o);
    ASSERT_EQ(d.channelCount(), 2); // Z is depth, never a channel
    ASSERT_EQ(d.sampleCount(), 2u);
    EXPECT_EQ(d.zFront()[0], 2.5f);
    EXPECT_EQ(d.channelData(0)[0], 0.25f);
    EXPECT_EQ(d.channelData(0)[1], 0.5f);
    EXPECT_EQ(d.channelData(1)[1], 0.5f);
    EXPECT_EQ(d.masks()[0], kMaskFull);
    EXPECT_EQ(d.flags()[0], kFlagHardSurface);
    EXPECT_TRUE(d.hasMasks());
}

TEST(Deepen, NamedDepthChannelNaNsAndErrors) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const FlatImage flat =
        makeFlat({"A", "depth"}, {{1, 1, 1, 1, 1, 1, 1, 1}, {1, nan, 3, 4, 5, 6, 7, 8}});
    DeepenOptions o;
    o.zChannel = "depth";
    DeepenStats stats;
    const DeepImage d = deepen(flat, o, &stats);
    EXPECT_EQ(d.channelCount(), 1);
    EXPECT_EQ(d.sampleCount(), 7u);
    EXPECT_EQ(stats.nanDepths, 1u);
    EXPECT_EQ(d.zFront()[1], 3.0f);
    // Without a Z channel the default is the constant depth.
    const DeepImage c = deepen(flat);
    EXPECT_EQ(c.channelCount(), 2);
    EXPECT_EQ(c.zFront()[0], 1.0f);
    o.zChannel = "Zdepth";
    EXPECT_THROW(deepen(flat, o), Error);
    DeepenOptions bad;
    bad.constantDepth = true;
    bad.depth = nan;
    EXPECT_THROW(deepen(flat, bad), Error);
}

TEST(Deepen, FlattenGivesTheFlatImageBack) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    const Box2i window(Imath::V2i(0, 0), Imath::V2i(31, 23));
    FlatImage flat(window, window, {"R", "G", "B", "A", "Z"});
    for (std::size_t p = 0; p < flat.pixelCount(); ++p) {
        const int kind = int(p % 5);
        const float a = kind == 0 ? 0.0f : kind == 1 ? 1.0f : u(rng);
        flat.plane(3)[p] = a;
        for (int c = 0; c < 3; ++c)
            flat.plane(c)[p] = kind == 0 && p % 2 ? 0.0f : a * u(rng) + (kind == 0 ? 0.1f : 0);
        flat.plane(4)[p] = kind == 2 ? kInf : 1 + 10 * u(rng);
    }
    const FlatImage back = flatten(deepen(flat));
    ASSERT_EQ(back.channelNames(), flat.channelNames());
    for (std::size_t p = 0; p < flat.pixelCount(); ++p) {
        for (int c = 0; c < 4; ++c) EXPECT_EQ(back.plane(c)[p], flat.plane(c)[p]) << p << " " << c;
        // Flattened Z is the depth of what adds alpha; +inf where nothing does.
        EXPECT_EQ(back.plane(4)[p], flat.plane(3)[p] > 0 ? flat.plane(4)[p] : kInf) << p;
    }
}
