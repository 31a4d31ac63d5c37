// The grid of volume slices (defocus_slices.h): steps of d up to n d, then steps of a factor
// 1 + r, odd in the slice index, every CoC scale in exactly one slice, the depths in order.
#include "defocus_slices.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace deep;
using namespace deep::detail;

namespace {

DefocusCamera lens() {
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.filmbackWidthMm = 36;
    c.imageWidthPx = 200;
    c.fStop = 2;
    c.focusDistance = 5;
    return c;
}

} // namespace

TEST(VolumeSlices, RatioZeroIsTheUniformGrid) {
    const VolumeSlices g(lens(), 0.5, 32.0);
    EXPECT_EQ(g.limit, 64);
    for (int j = -64; j <= 64; ++j) EXPECT_EQ(g.scaleOf(j), 0.5 * j);
    EXPECT_EQ(g.sliceOfScale(1.74), 3);
    EXPECT_EQ(g.sliceOfScale(-0.01), -1);
    EXPECT_EQ(g.sliceOfScale(1e9), 64);
}

TEST(VolumeSlices, LargeBlurGetsStepsOfAFractionOfItself) {
    const double d = 0.5, r = 0.25, maxR = 32;
    const VolumeSlices g(lens(), d, maxR, r);
    EXPECT_EQ(g.linear, 4); // steps of 0.5 px up to 2 px: there 0.25 of the CoC is 0.5 px
    EXPECT_DOUBLE_EQ(g.scaleOf(4), 2.0);
    EXPECT_DOUBLE_EQ(g.scaleOf(5), 2.5);
    EXPECT_DOUBLE_EQ(g.scaleOf(6), 3.125);
    EXPECT_DOUBLE_EQ(g.scaleOf(-6), -3.125);
    // 2 (1.25)^13 = 36.4 is the first scale past 32 px: 17 slices a side instead of 64.
    EXPECT_EQ(g.limit, 17);
    EXPECT_GE(g.scaleOf(g.limit), maxR);
    EXPECT_LT(g.scaleOf(g.limit - 1), maxR);
    float zPrev = 0;
    for (int j = -g.limit; j < g.limit; ++j) {
        const double a = g.scaleOf(j), b = g.scaleOf(j + 1);
        const double step = b - a;
        EXPECT_GE(step, d - 1e-12) << j;
        EXPECT_LE(step, std::max(d, r * std::max(std::abs(a), std::abs(b))) + 1e-12) << j;
        // Every scale inside the slice maps to it, at both of its ends too.
        for (double t : {1e-9, 0.25, 0.5, 0.75, 1 - 1e-9})
            EXPECT_EQ(g.sliceOfScale(a + t * step), j) << j << " " << t;
        const float z = g.boundary(j + 1);
        EXPECT_TRUE(z > zPrev || (std::isinf(z) && std::isinf(zPrev))) << j; // k -> A P / F
        zPrev = z;
    }
    EXPECT_EQ(g.sliceOfScale(-1e9), -g.limit);
    EXPECT_EQ(g.sliceOfScale(1e9), g.limit);
}
