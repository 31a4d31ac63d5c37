// What the fuzzers found in the operations (docs/robustness.md), as analytic cases. The inputs
// that found them are replayed as they were by corpus_test.cpp.
#include "deep_builder.h"

#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace deep;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

float channel(const FlatImage& f, const char* name, int x = 0) {
    return f.at(f.findChannel(name), x, 0);
}

// Two additive fragments of a volume whose alphas sum past 1 made an opaque log volume that was
// not turned into a point at its front (as every other opaque log volume is): its hazard was
// infinite inside, and the colour came out NaN and the alpha 0. Coincident samples in front send
// the pixel down the overlap path, where the fragments are summed.
TEST(FuzzFindings, AdditiveFragmentsSummingToAnOpaqueVolume) {
    const Flags add = kFlagAdditive;
    const DeepImage img = makePixel({{1, 1, 0.1f, 0, 0, 0},
                                     {1, 1, 0.1f, 0, 0, 0},
                                     {8, 12, 0.5f, 0, 0, 0.75f, 0, add},
                                     {8, 12, 0.5f, 0, 0, 0.75f, 0, add}});
    const FlatImage f = flatten(img);
    EXPECT_NEAR(channel(f, "R"), 0.2 + 1.0, 1e-6); // emission in front, then the opaque sum
    EXPECT_EQ(channel(f, "A"), 1.0f);
    EXPECT_EQ(channel(f, "Z"), 8.0f);
    FlattenOptions numeric;
    numeric.mode = FlattenMode::Numeric;
    EXPECT_NEAR(channel(flatten(img, numeric), "R"), 1.2, 1e-6);
}

// Colours near FLT_MAX summed past the float range became +inf; a wide filter then multiplied the
// infinity by the zero weights of far subpixels: NaN. Flattened values now saturate at FLT_MAX.
TEST(FuzzFindings, HugeColorsSaturateInsteadOfOverflowing) {
    const float big = std::numeric_limits<float>::max();
    const DeepImage img = makeImage(
        3, 1,
        {{{1, 1, 0.25f, 0, 0, 0.5f}}, {{1, 1, big, 0, 0, 0.5f}, {1, 1, big, 0, 0, 0.5f}}, {}});
    const FlatImage box = flatten(img);
    EXPECT_EQ(channel(box, "R", 1), big);
    for (PixelFilter filter : {PixelFilter::Box, PixelFilter::Gaussian, PixelFilter::Mitchell}) {
        FlattenOptions o;
        o.filter = filter;
        o.filterWidth = 3.0f;
        const FlatImage f = flatten(img, o);
        for (int x = 0; x < 3; ++x)
            for (const char* c : {"R", "G", "B", "A"})
                EXPECT_TRUE(std::isfinite(channel(f, c, x)))
                    << c << " at " << x << " filter " << int(filter);
    }
}

// An image without any channel (depths, masks and flags only) made holdout index an empty vector.
TEST(FuzzFindings, HoldoutOfImagesWithoutChannels) {
    DeepImage img(Box2i({0, 0}, {1, 0}), {});
    img.setSampleCounts(std::vector<std::uint32_t>{2, 1});
    for (std::size_t k = 0; k < 3; ++k) {
        img.zFront()[k] = img.zBack()[k] = float(k + 1);
        img.masks()[k] = k ? kMaskFull : 1;
    }
    img.setHasMasks(true);
    const DeepImage held = holdout(img, img);
    EXPECT_EQ(held.dataWindow(), img.dataWindow());
    EXPECT_EQ(held.sampleCount(), 0u);          // nothing to show: no alpha, no colour
    EXPECT_EQ(flatten(held).channelCount(), 1); // Z only
}

// Found in review while fixing the others: a ZBack of -inf in front of a finite Z made, once
// swapped, a volume from -inf (NaN fractions when cut). Dropped like a front at -inf.
TEST(FuzzFindings, ReversedDepthToMinusInfinityIsDropped) {
    const float inf = std::numeric_limits<float>::infinity();
    const DeepImage img = makePixel({{1, -inf, 0.5f, 0, 0, 0.5f}, {10, 10, 0, 1, 0, 1}});
    FlattenStats stats;
    const FlatImage f = flatten(img, {}, &stats);
    EXPECT_EQ(stats.badDepths, 1u);
    EXPECT_EQ(channel(f, "R"), 0.0f);
    EXPECT_EQ(channel(f, "G"), 1.0f);
    TidyStats ts;
    const DeepImage t = tidy(img, {0, {}, {}}, &ts);
    EXPECT_EQ(ts.droppedSamples, 1u);
    EXPECT_EQ(t.sampleCount(), 1u);
    const DeepImage far = makePixel({{100, 100, 0, 0, 0, 0.5f}});
    EXPECT_EQ(holdout(img, far).sampleCount(), 1u);
}

} // namespace
