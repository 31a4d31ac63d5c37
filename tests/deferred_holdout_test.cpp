// The paper's deferred holdout: mark one element matte, merge, flatten. Each element comes out
// cut out by the other, in any merge order, and the two cutouts add up to the full composite.
#include "ops_fixtures.h"

#include <deep/flag_edit.h>
#include <deep/flatten.h>
#include <deep/merge.h>

#include <gtest/gtest.h>

using namespace deep;
using deeptest::box;
using deeptest::buildImage;
using deeptest::channel;

namespace {

std::vector<Channel> rba() {
    return {channel("R"), channel("B"), channel("A")};
}

// Element A is red, element B blue. Pixel 0: A opaque on the left half at Z 1, B opaque over the
// whole pixel at Z 2. Pixel 1: A alpha 0.5 whole pixel at Z 1, B alpha 0.5 on the top half at
// Z 2. Pixel 2: overlapping volumes with masks (checked by the sum rule only).
DeepImage elementA() {
    return buildImage(box(0, 0, 2, 0), rba(),
                      {{0, 0, 1, 1, kMaskLeftHalf, kFlagHardSurface, {1, 0, 1}},
                       {1, 0, 1, 1, 0, 0, {0.5, 0, 0.5}},
                       {2, 0, 1, 3, kMaskBottomHalf, 0, {0.3, 0, 0.6}},
                       {2, 0, 4, 4, kMaskFull, kFlagHardSurface, {0.2, 0, 0.2}}});
}
DeepImage elementB() {
    return buildImage(box(0, 0, 2, 0), rba(),
                      {{0, 0, 2, 2, 0, kFlagHardSurface, {0, 1, 1}},
                       {1, 0, 2, 2, kMaskTopHalf, 0, {0, 0.5, 0.5}},
                       {2, 0, 2, 5, kMaskLeftHalf, kFlagHardSurface, {0, 0.7, 0.9}},
                       {2, 0, 0.5, 0.5, subpixelBit(1, 1), 0, {0, 0.25, 0.5}}});
}

FlatImage flattenMerge(const DeepImage& first, const DeepImage& second) {
    FlattenOptions o;
    o.depth = false;
    o.channels = {"R", "B", "A"};
    return flatten(merge({&first, &second}), o);
}

} // namespace

TEST(DeferredHoldout, MutualCutoutInEveryOrder) {
    const DeepImage a = elementA(), b = elementB();
    DeepImage aMatte = a, bMatte = b;
    setMatte(aMatte, true);
    setMatte(bMatte, true);
    for (bool swap : {false, true}) {
        const FlatImage bCut = swap ? flattenMerge(b, aMatte) : flattenMerge(aMatte, b);
        const FlatImage aCut = swap ? flattenMerge(bMatte, a) : flattenMerge(a, bMatte);
        const FlatImage full = swap ? flattenMerge(b, a) : flattenMerge(a, b);
        // Pixel 0: B is hidden on the left by A; A is in front of B, so nothing cuts it.
        EXPECT_NEAR(bCut.at(0, 0, 0), 0.0, 1e-6);
        EXPECT_NEAR(bCut.at(1, 0, 0), 0.5, 1e-6);
        EXPECT_NEAR(bCut.at(2, 0, 0), 0.5, 1e-6);
        EXPECT_NEAR(aCut.at(0, 0, 0), 0.5, 1e-6);
        EXPECT_NEAR(aCut.at(1, 0, 0), 0.0, 1e-6);
        EXPECT_NEAR(aCut.at(2, 0, 0), 0.5, 1e-6);
        // Pixel 1: B on the top half behind A's 0.5: 0.25 there, 0.125 over the pixel.
        EXPECT_NEAR(bCut.at(1, 1, 0), 0.125, 1e-6);
        EXPECT_NEAR(bCut.at(2, 1, 0), 0.125, 1e-6);
        EXPECT_NEAR(aCut.at(0, 1, 0), 0.5, 1e-6);
        EXPECT_NEAR(aCut.at(2, 1, 0), 0.5, 1e-6);
        // Matte samples emit nothing: no red in B's cutout, no blue in A's.
        for (int x = 0; x < 3; ++x) {
            EXPECT_EQ(bCut.at(0, x, 0), 0.0f) << x;
            EXPECT_EQ(aCut.at(1, x, 0), 0.0f) << x;
        }
        // The two cutouts add up to the composite of both, volumes and masks included.
        for (int c = 0; c < 3; ++c)
            for (int x = 0; x < 3; ++x)
                EXPECT_NEAR(aCut.at(c, x, 0) + bCut.at(c, x, 0), full.at(c, x, 0), 1e-6)
                    << "channel " << c << " pixel " << x;
    }
}

TEST(DeferredHoldout, ClearingTheMatteGivesBackTheElement) {
    const DeepImage a = elementA(), b = elementB();
    DeepImage aMatte = a;
    setMatte(aMatte, true);
    setMatte(aMatte, false);
    const FlatImage restored = flattenMerge(aMatte, b), full = flattenMerge(a, b);
    for (int c = 0; c < 3; ++c)
        for (int x = 0; x < 3; ++x) EXPECT_EQ(restored.at(c, x, 0), full.at(c, x, 0));
}
