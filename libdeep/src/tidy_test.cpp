#include "deep_builder.h"

#include <deep/deep_state.h>
#include <deep/flatten.h>
#include <deep/tidy.h>

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace deep;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

float channel(const DeepImage& img, const char* name, std::size_t i) {
    return img.channelData(img.findChannel(name))[i];
}

} // namespace

TEST(Tidy, SplitsAVolumeAtAPointInsideIt) {
    // OpenEXR's vector: alpha 0.5 over [0, 2] cut at 1 gives two pieces of 1 - sqrt(0.5).
    const DeepImage t = tidy(makePixel({{0, 2, 0.5, 0, 0, 0.5}, {1, 1, 0, 1, 0, 1}}));
    ASSERT_EQ(t.sampleCount(), 3u);
    EXPECT_EQ(t.zFront()[0], 0.0f);
    EXPECT_EQ(t.zBack()[0], 1.0f);
    EXPECT_NEAR(channel(t, "A", 0), 1 - std::sqrt(0.5), 1e-7);
    EXPECT_NEAR(channel(t, "R", 0), 1 - std::sqrt(0.5), 1e-7); // colour per alpha stays 1
    EXPECT_EQ(t.zFront()[1], 1.0f); // the point
    EXPECT_EQ(t.zBack()[1], 1.0f);
    EXPECT_EQ(t.zFront()[2], 1.0f);
    EXPECT_EQ(t.zBack()[2], 2.0f);
    EXPECT_NEAR(channel(t, "A", 2), 1 - std::sqrt(0.5), 1e-7);
    EXPECT_EQ(t.state(), DeepState::Tidy);
}

TEST(Tidy, MergesCoincidentSamples) {
    const DeepImage t = tidy(makePixel({{1, 1, 0.5, 0, 0, 0.5}, {1, 1, 0, 0.5, 0, 0.5}}));
    ASSERT_EQ(t.sampleCount(), 1u);
    EXPECT_NEAR(channel(t, "A", 0), 0.75, 1e-7);
    EXPECT_NEAR(channel(t, "R", 0), 0.375, 1e-7);
    EXPECT_NEAR(channel(t, "G", 0), 0.375, 1e-7);
}

TEST(Tidy, KeepsSamplesWithDifferentMasksOrFlagsApart) {
    const DeepImage t = tidy(makePixel({{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kFlagHardSurface},
                                        {1, 1, 0, 0, 1, 1, kMaskRightHalf, kFlagHardSurface},
                                        {1, 1, 0, 1, 0, 1, kMaskRightHalf, kFlagMatte}}));
    EXPECT_EQ(t.sampleCount(), 3u);
}

TEST(Tidy, PreservesTheFlattenedPicture) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<std::vector<S>> pixels;
    const Mask masks[] = {0, kMaskFull, kMaskLeftHalf, kMaskTopHalf, 0x00FF00FF00FF00FFULL};
    for (int p = 0; p < 400; ++p) {
        std::vector<S> s;
        const int n = p % 9;
        for (int i = 0; i < n; ++i) {
            const float z = float(int(u(rng) * 6)) * 0.5f; // shared boundaries are common
            const float len = u(rng) < 0.4f ? 0.0f : float(int(u(rng) * 4)) * 0.5f;
            const float a = u(rng) < 0.1f ? 1.0f : u(rng);
            const Flags f = (u(rng) < 0.3f ? kFlagHardSurface : 0) | (u(rng) < 0.1f ? kFlagMatte : 0);
            s.push_back({z, z + len, a * u(rng), a * u(rng), a * u(rng), a, masks[int(u(rng) * 5)], f});
        }
        pixels.push_back(s);
    }
    const DeepImage img = makeImage(20, 20, pixels);
    TidyStats stats;
    const DeepImage t = tidy(img, {0, {}, {}}, &stats);
    EXPECT_GT(stats.splits, 0u);
    EXPECT_GT(stats.merges, 0u);
    EXPECT_GE(int(measureState(t).state), int(DeepState::Sorted));
    const FlatImage a = flatten(img), b = flatten(t);
    for (int c = 0; c < a.channelCount(); ++c)
        for (std::size_t i = 0; i < a.pixelCount(); ++i) {
            if (a.plane(c)[i] == b.plane(c)[i]) continue; // also equal infinite Z
            ASSERT_NEAR(a.plane(c)[i], b.plane(c)[i], 2e-6) << a.channelNames()[c] << " pixel " << i;
        }
    // Masks and flags are carried through: every output mask is one of the input masks.
    for (std::size_t i = 0; i < t.sampleCount(); ++i)
        EXPECT_TRUE(std::find(std::begin(masks), std::end(masks), t.masks()[i]) != std::end(masks));
    // Same bits for any thread count.
    const DeepImage t1 = tidy(img, {1, {}, {}});
    ASSERT_EQ(t1.sampleCount(), t.sampleCount());
    EXPECT_EQ(std::memcmp(t1.channelData(0), t.channelData(0), 4 * t.sampleCount()), 0);
}

TEST(Tidy, LegacyVolumesBecomeTidy) {
    const DeepImage t = tidy(makePixel({{0, 4, 0.2f, 0, 0, 0.6f}, {1, 3, 0, 0.5f, 0, 0.7f}, {2, 2, 0, 0, 0.3f, 0.4f},
                                        {2, 5, 0.1f, 0.1f, 0.1f, 0.9f}}));
    EXPECT_EQ(measureState(t).state, DeepState::Tidy);
}

TEST(Tidy, HalfChannelsHoldHalfValuesAfterASplit) {
    // A volume of alpha 0.3 cut at 1/3 and 2/3 of its depth by two points: its pieces' alphas
    // and colours are not half values unless rounded, and a HALF channel must hold what the
    // file will store (else flattening the tidy image and its written file differ).
    DeepImage image(Box2i({0, 0}, {0, 0}), {{"R", ChannelType::Half}, {"A", ChannelType::Half}});
    image.setSampleCounts(std::vector<std::uint32_t>{3});
    const float zf[] = {0, 1, 2}, zb[] = {3, 1, 2}, a[] = {0.3f, 0.5f, 0.25f};
    for (std::size_t i = 0; i < 3; ++i) {
        image.zFront()[i] = zf[i];
        image.zBack()[i] = zb[i];
        image.channelData(1)[i] = float(Imath::half(a[i]));
        image.channelData(0)[i] = float(Imath::half(a[i] * 0.7f));
    }
    image.setHasZBack(true);
    const DeepImage t = tidy(image);
    ASSERT_EQ(t.sampleCount(), 5u); // three volume pieces and the two points
    for (int c = 0; c < 2; ++c)
        for (std::size_t i = 0; i < t.sampleCount(); ++i) {
            const float v = t.channelData(c)[i];
            EXPECT_EQ(v, float(Imath::half(v))) << "channel " << c << " sample " << i;
        }
}
