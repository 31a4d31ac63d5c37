#include <deep/error.h>
#include <deep/flag_edit.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

using namespace deep;
using deeptest::box;
using deeptest::buildImage;
using deeptest::channel;

namespace {

// Legacy samples at (0,0): id 1..5, point samples at Z 1, 2 and volumes [2.5,3], [3,4], [0,1].
DeepImage legacyImage() {
    DeepImage image =
        buildImage(box(0, 0, 1, 0),
                   {channel("R"), channel("A"), channel("id", ChannelType::Uint), channel("fid")},
                   {{0, 0, 1, 1, 0, 0, {.1, .5, 1, 1.4}},
                    {0, 0, 2, 2, 0, 0, {.2, .5, 2, 1.6}},
                    {0, 0, 2.5, 3, 0, 0, {.3, .5, 3, -2.2}},
                    {1, 0, 3, 4, 0, 0, {.4, .5, 4, 2.5}},
                    {1, 0, 0, 1, 0, 0, {.5, .5, 5, 3.0}}});
    EXPECT_FALSE(image.hasMasks());
    return image;
}

std::vector<bool> matteFlags(const DeepImage& image) {
    std::vector<bool> m;
    for (std::size_t i = 0; i < image.sampleCount(); ++i) m.push_back(isMatte(image.flags()[i]));
    return m;
}

} // namespace

TEST(FlagEdit, MatteAllIsReversibleAndLeavesValuesAlone) {
    const DeepImage original = legacyImage();
    DeepImage image = original;
    EXPECT_EQ(setMatte(image, true), 5u);
    EXPECT_TRUE(image.hasMasks()); // so the flags are written
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        EXPECT_EQ(image.flags()[i], kFlagMatte);
        EXPECT_EQ(image.masks()[i], 0u);
    }
    EXPECT_EQ(image.channelData(0)[3], original.channelData(0)[3]);
    setMatte(image, false);
    EXPECT_EQ(deeptest::bitDifference(image, original), "");
}

TEST(FlagEdit, OtherFlagBitsSurvive) {
    DeepImage image = buildImage(box(0, 0, 0, 0), {channel("A")},
                                 {{0,
                                   0,
                                   1,
                                   1,
                                   kMaskLeftHalf,
                                   withPartialCount(kFlagAdditive | kFlagHardSurface, 77) | 0x10000,
                                   {1}}});
    const Flags before = image.flags()[0];
    setMatte(image, true);
    EXPECT_EQ(image.flags()[0], before | kFlagMatte);
    setHardSurface(image, false);
    EXPECT_EQ(image.flags()[0], (before | kFlagMatte) & ~kFlagHardSurface);
    setMatte(image, false);
    setHardSurface(image, true);
    EXPECT_EQ(image.flags()[0], before);
    EXPECT_EQ(image.masks()[0], kMaskLeftHalf);
}

TEST(FlagEdit, SelectByUintAndRoundedFloatId) {
    DeepImage image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byId("id", 3)}), 1u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, false, true, false, false}));
    image = legacyImage();
    // fid 1.4 -> 1, 1.6 -> 2, -2.2 -> -2, 2.5 -> 3 (half away from zero), 3.0 -> 3.
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byId("fid", 2)}), 1u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, true, false, false, false}));
    image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byId("fid", 3)}), 2u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, false, false, true, true}));
    image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byId("fid", -2)}), 1u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, false, true, false, false}));
}

TEST(FlagEdit, SelectByDepth) {
    // [1, 2.5]: point 1 and 2 are in (inclusive), [2.5, 3] only touches, [3, 4] is out, [0, 1]
    // touches.
    DeepImage image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byDepth(1, 2.5f)}), 2u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{true, true, false, false, false}));
    image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byDepth(1, 2.5f, true)}), 3u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, false, true, true, true}));
    image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byDepth(2.9f, 3.1f)}), 2u);
    EXPECT_EQ(matteFlags(image), (std::vector<bool>{false, false, true, true, false}));
}

TEST(FlagEdit, CombineAndInvert) {
    DeepImage image = legacyImage();
    SampleSelection sel = SampleSelection::byDepth(0, 10);
    sel.idChannel = "id";
    sel.idValue = 4;
    EXPECT_EQ(setHardSurface(image, true, {sel}), 1u);
    sel.invert = true;
    image = legacyImage();
    EXPECT_EQ(setHardSurface(image, true, {sel}), 4u);
    for (std::size_t i = 0; i < image.sampleCount(); ++i)
        EXPECT_EQ(isHardSurface(image.flags()[i]), image.uintData(2)[i] != 4);
}

TEST(FlagEdit, NothingSelectedKeepsALegacyImageLegacy) {
    DeepImage image = legacyImage();
    EXPECT_EQ(setMatte(image, true, {SampleSelection::byId("id", 99)}), 0u);
    EXPECT_FALSE(image.hasMasks());
    EXPECT_EQ(setMatte(image, false), 5u);
    EXPECT_FALSE(image.hasMasks());
}

TEST(FlagEdit, BadSelectionsAreErrors) {
    DeepImage image = legacyImage();
    EXPECT_THROW(setMatte(image, true, {SampleSelection::byId("objectId", 1)}), Error);
    EXPECT_THROW(setMatte(image, true, {SampleSelection::byDepth(3, 2)}), Error);
}

TEST(FlagEdit, SameBitsForAnyThreadCount) {
    const DeepImage image = deeptest::randomImage(
        box(0, 0, 200, 150), {channel("A"), channel("id", ChannelType::Uint)}, 4);
    DeepImage one = image, two = image;
    SampleSelection sel = SampleSelection::byDepth(2, 3);
    sel.idChannel = "id";
    sel.idValue = 1;
    EXPECT_EQ(setMatte(one, true, {sel, 1}), setMatte(two, true, {sel, 2}));
    setHardSurface(one, false, {{}, 1});
    setHardSurface(two, false, {{}, 2});
    EXPECT_EQ(deeptest::bitDifference(one, two), "");
}
