#include <deep/flags.h>
#include <deep/mask.h>

#include <gtest/gtest.h>

using namespace deep;

TEST(Mask, BitIndexIsRowFromTheBottom) {
    EXPECT_EQ(subpixelIndex(0, 0), 0);
    EXPECT_EQ(subpixelIndex(7, 0), 7);
    EXPECT_EQ(subpixelIndex(0, 1), 8);
    EXPECT_EQ(subpixelIndex(7, 7), 63);
    EXPECT_EQ(subpixelBit(7, 7), Mask(1) << 63);
}

TEST(Mask, SetTestClear) {
    Mask m = kMaskEmpty;
    m = setSubpixel(m, 3, 5);
    EXPECT_TRUE(testSubpixel(m, 3, 5));
    EXPECT_FALSE(testSubpixel(m, 5, 3));
    EXPECT_EQ(bitCount(m), 1);
    EXPECT_EQ(clearSubpixel(m, 3, 5), kMaskEmpty);
    // OpenDCX's isSubpixelOn tests `m & index`; index 3 would then look "on" for mask 0b11.
    EXPECT_FALSE(testSubpixel(Mask(0x3), 3, 0));
}

TEST(Mask, HalvesAreWhatTheirNamesSay) {
    for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
            EXPECT_EQ(testSubpixel(kMaskLeftHalf, sx, sy), sx < 4);
            EXPECT_EQ(testSubpixel(kMaskRightHalf, sx, sy), sx >= 4);
            EXPECT_EQ(testSubpixel(kMaskBottomHalf, sx, sy), sy < 4);
            EXPECT_EQ(testSubpixel(kMaskTopHalf, sx, sy), sy >= 4);
        }
    EXPECT_EQ(kMaskLeftHalf | kMaskRightHalf, kMaskFull);
    EXPECT_EQ(kMaskBottomHalf & kMaskTopHalf, kMaskEmpty);
}

TEST(Mask, LegacyAndFullCoverTheWholePixel) {
    EXPECT_TRUE(coversWholePixel(kMaskEmpty));
    EXPECT_TRUE(coversWholePixel(kMaskFull));
    EXPECT_FALSE(coversWholePixel(kMaskLeftHalf));
    EXPECT_FLOAT_EQ(coverage(kMaskEmpty), 1.0f);
    EXPECT_FLOAT_EQ(coverage(kMaskFull), 1.0f);
    EXPECT_FLOAT_EQ(coverage(kMaskLeftHalf), 0.5f);
    EXPECT_FLOAT_EQ(coverage(subpixelBit(2, 2)), 1.0f / 64.0f);
    for (int b = 0; b < 64; ++b) {
        EXPECT_TRUE(coversSubpixel(kMaskEmpty, b));
        EXPECT_TRUE(coversSubpixel(kMaskFull, b));
    }
    EXPECT_TRUE(coversSubpixel(kMaskLeftHalf, 0));
    EXPECT_FALSE(coversSubpixel(kMaskLeftHalf, 4));
}

TEST(Flags, BitsAndPartialCount) {
    EXPECT_TRUE(isVolumetric(kFlagsNone));
    EXPECT_TRUE(isHardSurface(kFlagHardSurface));
    EXPECT_TRUE(isMatte(kFlagMatte | kFlagHardSurface));
    EXPECT_FALSE(isMatte(kFlagAdditive));
    Flags f = withPartialCount(kFlagAdditive, 128);
    EXPECT_EQ(f, 0x8004u);
    EXPECT_EQ(partialCount(f), 128);
    EXPECT_FLOAT_EQ(partialWeight(f), 0.5f);
    EXPECT_EQ(partialCount(withPartialCount(f, 0)), 0);
    EXPECT_TRUE(isAdditive(withPartialCount(f, 0)));
}
