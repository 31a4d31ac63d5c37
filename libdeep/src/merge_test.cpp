#include <deep/error.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace deep;
using deeptest::box;
using deeptest::buildImage;
using deeptest::channel;
using deeptest::sampleAt;

TEST(Merge, UnionOfWindowsAndChannels) {
    DeepImage a = buildImage(box(0, 0, 1, 0), {channel("R"), channel("A", ChannelType::Half)},
                             {{0, 0, 2, 2, kMaskLeftHalf, kFlagHardSurface, {0.25, 0.5}}});
    DeepImage b = buildImage(
        box(1, 0, 2, 1),
        {channel("G", ChannelType::Half), channel("A"), channel("id", ChannelType::Uint)},
        {{1, 0, 1, 3, 0, 0, {0.125, 0.75, 42}}, {2, 1, 5, 5, 0, 0, {1, 1, 7}}});
    b.setHasMasks(false);
    a.setDisplayWindow(box(0, 0, 9, 9));
    b.setDisplayWindow(box(-5, 0, 3, 3));
    a.header().insert("owner", Imf::StringAttribute("first"));
    const DeepImage m = merge({&a, &b});
    EXPECT_EQ(m.dataWindow(), box(0, 0, 2, 1));
    EXPECT_EQ(m.displayWindow(), box(-5, 0, 9, 9));
    ASSERT_EQ(m.channelCount(), 4);
    // Name order; the widest type wins.
    EXPECT_EQ(m.channels()[0].name, "A");
    EXPECT_EQ(m.channels()[0].type, ChannelType::Float);
    EXPECT_EQ(m.channels()[1].name, "G");
    EXPECT_EQ(m.channels()[1].type, ChannelType::Half);
    EXPECT_EQ(m.channels()[2].name, "R");
    EXPECT_EQ(m.channels()[3].name, "id");
    EXPECT_EQ(m.channels()[3].type, ChannelType::Uint);
    EXPECT_TRUE(m.hasMasks());
    EXPECT_EQ(m.state(), DeepState::Sorted);
    EXPECT_NE(m.header().findTypedAttribute<Imf::StringAttribute>("owner"), nullptr);
    EXPECT_EQ(m.sampleCount(), 3u);
    EXPECT_EQ(m.sampleCount(0, 0), 1u);
    EXPECT_EQ(m.sampleCount(0, 1), 0u);
    // (1,0): b's sample only (a has no samples there); missing channels read as 0.
    ASSERT_EQ(m.sampleCount(1, 0), 1u);
    const auto s = sampleAt(m, 1, 0, 0);
    EXPECT_EQ(s.values, (std::vector<double>{0.75, 0.125, 0, 42}));
    EXPECT_EQ(s.zb, 3.0f);
    const auto t = sampleAt(m, 0, 0, 0);
    EXPECT_EQ(t.values, (std::vector<double>{0.5, 0, 0.25, 0}));
    EXPECT_EQ(t.mask, kMaskLeftHalf);
    EXPECT_EQ(t.flags, kFlagHardSurface);
}

TEST(Merge, UintAgainstFloatIsAnError) {
    const DeepImage a = buildImage(box(0, 0, 0, 0), {channel("id", ChannelType::Uint)}, {});
    const DeepImage b = buildImage(box(0, 0, 0, 0), {channel("id", ChannelType::Float)}, {});
    try {
        merge({&a, &b});
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("channel id"), std::string::npos) << e.what();
    }
    EXPECT_THROW(merge({}), Error);
}

TEST(Merge, SamplesSortedByDepthThenBits) {
    // Same Z: ZBack decides; same Z and ZBack: flags, then mask, then values.
    const DeepImage a = buildImage(box(0, 0, 0, 0), {channel("A")},
                                   {{0, 0, 3, 3, 0, 0, {0.1}},
                                    {0, 0, 1, 4, 0, 0, {0.2}},
                                    {0, 0, 1, 2, 5, 1, {0.3}},
                                    {0, 0, 1, 2, 5, 0, {0.4}}});
    const DeepImage b = buildImage(box(0, 0, 0, 0), {channel("A")},
                                   {{0, 0, 1, 2, 4, 0, {0.5}},
                                    {0, 0, 1, 2, 5, 0, {0.35}},
                                    {0, 0, -0.0f, -0.0f, 0, 0, {0.6}},
                                    {0, 0, 0.0f, 0.0f, 0, 0, {0.7}}});
    const DeepImage m = merge({&b, &a});
    ASSERT_EQ(m.sampleCount(0, 0), 8u);
    std::vector<float> alphas;
    for (std::uint32_t k = 0; k < 8; ++k) alphas.push_back(float(sampleAt(m, 0, 0, k).values[0]));
    EXPECT_EQ(alphas, (std::vector<float>{0.6f, 0.7f, 0.5f, 0.35f, 0.4f, 0.3f, 0.2f, 0.1f}));
    EXPECT_TRUE(std::signbit(m.zFront()[0]));
    EXPECT_EQ(deeptest::bitDifference(m, merge({&a, &b})), "");
}

TEST(Merge, AnyInputOrderGivesTheSameBits) {
    const std::vector<Channel> c1 = {channel("R"), channel("A")};
    const std::vector<Channel> c2 = {channel("G", ChannelType::Half),
                                     channel("A", ChannelType::Half),
                                     channel("id", ChannelType::Uint)};
    const std::vector<Channel> c3 = {channel("R", ChannelType::Half), channel("B"), channel("A")};
    const DeepImage a = deeptest::randomImage(box(0, 0, 20, 15), c1, 1);
    const DeepImage b = deeptest::randomImage(box(5, -3, 30, 10), c2, 2);
    const DeepImage c = deeptest::randomImage(box(-4, 2, 12, 22), c3, 3);
    std::vector<const DeepImage*> order = {&a, &b, &c};
    std::sort(order.begin(), order.end());
    const DeepImage reference = merge(order);
    EXPECT_EQ(reference.sampleCount(), a.sampleCount() + b.sampleCount() + c.sampleCount());
    int permutations = 0;
    do {
        EXPECT_EQ(deeptest::bitDifference(merge(order), reference), "");
        ++permutations;
    } while (std::next_permutation(order.begin(), order.end()));
    EXPECT_EQ(permutations, 6);
}

TEST(Merge, InputsAlreadyInOrderAreMergedToTheBitsOfASort) {
    // Sorted inputs take the linear merge of runs, unsorted ones the sort; ties (an input given
    // twice) and an odd number of runs included.
    const std::vector<Channel> c = {channel("R"), channel("A"), channel("id", ChannelType::Uint)};
    const DeepImage a = deeptest::randomImage(box(0, 0, 20, 15), c, 11);
    const DeepImage b = deeptest::randomImage(box(3, 2, 25, 18), c, 12);
    const DeepImage sa = merge({&a}), sb = merge({&b});
    const DeepImage reference = merge({&a, &a, &b});
    EXPECT_EQ(reference.sampleCount(), 2 * a.sampleCount() + b.sampleCount());
    EXPECT_EQ(deeptest::bitDifference(merge({&sa, &sa, &sb}), reference), "");
    EXPECT_EQ(deeptest::bitDifference(merge({&sb, &a, &sa}), reference), "");
    // Every pixel of the result is in the order, sample to sample.
    for (int y = 0; y <= 18; ++y)
        for (int x = 0; x <= 25; ++x)
            for (std::uint32_t k = 1; k < reference.sampleCount(x, y); ++k) {
                const std::size_t i = reference.samples(x, y).begin + k;
                EXPECT_LE(reference.zFront()[i - 1], reference.zFront()[i]);
            }
}

TEST(Merge, EveryMaskAndFlagBitSurvives) {
    const DeepImage a = deeptest::randomImage(box(0, 0, 15, 15), {channel("A")}, 7);
    const DeepImage b = deeptest::randomImage(box(0, 0, 15, 15), {channel("A")}, 8);
    const DeepImage m = merge({&a, &b});
    // The multiset of (mask, flags) of each pixel is the union of the inputs'.
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            std::vector<std::pair<Mask, Flags>> in, out;
            for (const DeepImage* im : {&a, &b})
                for (std::uint32_t k = 0; k < im->sampleCount(x, y); ++k) {
                    const auto s = sampleAt(*im, x, y, k);
                    in.push_back({s.mask, s.flags});
                }
            for (std::uint32_t k = 0; k < m.sampleCount(x, y); ++k) {
                const auto s = sampleAt(m, x, y, k);
                out.push_back({s.mask, s.flags});
            }
            std::sort(in.begin(), in.end());
            std::sort(out.begin(), out.end());
            EXPECT_EQ(in, out) << x << "," << y;
        }
}

TEST(Merge, OneInputIsItsOwnSortedCopy) {
    const DeepImage a = buildImage(box(0, 0, 0, 0), {channel("A")},
                                   {{0, 0, 2, 2, 0, 0, {0.5}}, {0, 0, 1, 1, 0, 0, {0.25}}});
    const DeepImage m = merge({&a});
    EXPECT_EQ(sampleAt(m, 0, 0, 0).zf, 1.0f);
    EXPECT_EQ(sampleAt(m, 0, 0, 1).zf, 2.0f);
}

TEST(Merge, SameBitsForAnyThreadCount) {
    const DeepImage a = deeptest::randomImage(box(0, 0, 120, 90), {channel("R"), channel("A")}, 31);
    const DeepImage b =
        deeptest::randomImage(box(30, 20, 160, 130), {channel("A"), channel("Z2")}, 32);
    MergeOptions one, two;
    one.threads = 1;
    two.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(merge({&a, &b}, one), merge({&b, &a}, two)), "");
}

TEST(Merge, TidyOptionIsTidyOfTheMergeInAnyOrder) {
    const DeepImage a = deeptest::randomImage(box(0, 0, 20, 20), {channel("R"), channel("A")}, 41);
    const DeepImage b = deeptest::randomImage(box(10, 5, 30, 25), {channel("A")}, 42);
    MergeOptions o;
    o.tidy = true;
    const DeepImage ab = merge({&a, &b}, o);
    EXPECT_EQ(deeptest::bitDifference(ab, tidy(merge({&a, &b}))), "");
    EXPECT_EQ(deeptest::bitDifference(ab, merge({&b, &a}, o)), "");
    // The random samples overlap, so tidying changes them.
    EXPECT_NE(ab.sampleCount(), a.sampleCount() + b.sampleCount());
}
