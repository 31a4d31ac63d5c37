#include <deep/coverage.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <Imath/half.h>
#include <gtest/gtest.h>

using namespace deep;
using deeptest::box;
using deeptest::buildImage;
using deeptest::channel;
using deeptest::sampleAt;

namespace {

DeepImage coverageImage() {
    const Mask three = subpixelBit(0, 0) | subpixelBit(5, 2) | subpixelBit(7, 7);
    return buildImage(
        box(0, 0, 4, 0),
        {channel("R"), channel("A", ChannelType::Half), channel("id", ChannelType::Uint)},
        {{0, 0, 1, 1, kMaskLeftHalf, kFlagHardSurface, {0.8, 1.0, 9}},
         {1, 0, 1, 2, 0, 0, {0.3, 0.5, 9}},
         {2, 0, 1, 1, kMaskFull, 0, {0.3, 0.5, 9}},
         {3, 0, 1, 1, subpixelBit(3, 3), kFlagMatte, {0.64, 0.32, 9}},
         {4, 0, 1, 1, three, 0, {0.7, 0.9, 9}}});
}

} // namespace

TEST(Coverage, PremultiplyScalesColorAndAlphaByTheMaskedFraction) {
    const DeepImage original = coverageImage();
    DeepImage image = original;
    premultiplyCoverage(image);
    // Half the pixel, opaque: what a legacy reader should see is alpha 0.5.
    EXPECT_EQ(sampleAt(image, 0, 0, 0).values, (std::vector<double>{0.4f, 0.5, 9}));
    // Legacy and full masks cover the whole pixel: unchanged.
    EXPECT_EQ(sampleAt(image, 1, 0, 0).values, sampleAt(original, 1, 0, 0).values);
    EXPECT_EQ(sampleAt(image, 2, 0, 0).values, sampleAt(original, 2, 0, 0).values);
    // A is HALF: the result is rounded to half, as the file will hold it.
    const float a3 = float(Imath::half(0.32f)), a4 = float(Imath::half(0.9f));
    EXPECT_EQ(sampleAt(image, 3, 0, 0).values, (std::vector<double>{0.01f, a3 / 64, 9}));
    EXPECT_FLOAT_EQ(float(sampleAt(image, 4, 0, 0).values[0]), 0.7f * 3 / 64);
    EXPECT_EQ(float(sampleAt(image, 4, 0, 0).values[1]), float(Imath::half(a4 * 3 / 64)));
    // Masks, flags, depths and ids are untouched.
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        EXPECT_EQ(image.masks()[i], original.masks()[i]);
        EXPECT_EQ(image.flags()[i], original.flags()[i]);
        EXPECT_EQ(image.zBack()[i], original.zBack()[i]);
        EXPECT_EQ(image.uintData(2)[i], 9u);
    }
}

TEST(Coverage, UnpremultiplyUndoesIt) {
    const DeepImage original = coverageImage();
    DeepImage image = original;
    premultiplyCoverage(image);
    unpremultiplyCoverage(image);
    // Exact where the coverage is a power of two (pixels 0..3), within an ulp for 3/64.
    for (int x = 0; x < 4; ++x)
        EXPECT_EQ(sampleAt(image, x, 0, 0).values, sampleAt(original, x, 0, 0).values) << x;
    EXPECT_FLOAT_EQ(float(sampleAt(image, 4, 0, 0).values[0]), 0.7f);
    EXPECT_NEAR(sampleAt(image, 4, 0, 0).values[1], 0.9, 1e-3); // half precision
}

TEST(Coverage, SameBitsForAnyThreadCount) {
    const DeepImage image =
        deeptest::randomImage(box(0, 0, 300, 200), {channel("R"), channel("A")}, 8);
    DeepImage one = image, two = image;
    premultiplyCoverage(one, {1, {}});
    premultiplyCoverage(two, {2, {}});
    EXPECT_EQ(deeptest::bitDifference(one, two), "");
    EXPECT_NE(deeptest::bitDifference(one, image), "");
    unpremultiplyCoverage(one, {1, {}});
    unpremultiplyCoverage(two, {2, {}});
    EXPECT_EQ(deeptest::bitDifference(one, two), "");
}
