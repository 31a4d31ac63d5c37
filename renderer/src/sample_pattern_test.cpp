#include "sample_pattern.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <utility>
#include <vector>

namespace render {
namespace {

TEST(SamplePattern, MasksOfTheRaysPartitionThePixel) {
    for (int spp : {64, 16, 4, 1}) {
        const SamplePattern p(spp, 7, 0.0, 0.5);
        deep::Mask all = 0;
        for (int r = 0; r < spp; ++r) {
            const CameraSample s = p.sample(3, 5, r);
            EXPECT_EQ(deep::bitCount(s.mask), 64 / spp) << spp;
            EXPECT_EQ(all & s.mask, 0u) << "overlap at ray " << r << " of " << spp;
            all |= s.mask;
        }
        EXPECT_EQ(all, deep::kMaskFull) << spp;
    }
}

bool sameBits(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

// A pixel's samples made at once are sample()'s, bit for bit; without the lens, its point is 0.
TEST(SamplePattern, APixelAtOnceIsEachSampleBitForBit) {
    for (int spp : {64, 16, 4, 1}) {
        const SamplePattern p(spp, 11, 0.25, 0.75);
        std::vector<CameraSample> all(std::size_t(spp) * 2);
        for (const auto& [px, py] : {std::pair{0, 0}, {37, 5}, {-3, 1000}}) {
            p.pixel(px, py, true, all.data());
            p.pixel(px, py, false, all.data() + spp);
            for (int r = 0; r < spp; ++r) {
                const CameraSample s = p.sample(px, py, r), a = all[std::size_t(r)],
                                   b = all[std::size_t(spp + r)];
                EXPECT_TRUE(sameBits(s.x, a.x) && sameBits(s.y, a.y) && sameBits(s.time, a.time));
                EXPECT_TRUE(sameBits(s.lensX, a.lensX) && sameBits(s.lensY, a.lensY));
                EXPECT_EQ(s.mask, a.mask);
                EXPECT_TRUE(sameBits(s.x, b.x) && sameBits(s.y, b.y) && sameBits(s.time, b.time));
                EXPECT_EQ(s.mask, b.mask);
                EXPECT_EQ(b.lensX, 0.0f);
                EXPECT_EQ(b.lensY, 0.0f);
            }
            // The lens points are not all at the centre (the test above would pass trivially).
            EXPECT_NE(all[0].lensX, 0.0f);
        }
    }
}

TEST(SamplePattern, EachPositionLiesInTheSubpixelsOfItsMask) {
    const SamplePattern p(64, 1, 0.0, 1.0);
    for (int r = 0; r < 64; ++r) {
        const CameraSample s = p.sample(10, 20, r);
        // subpixel of the position, sy counted from the bottom of the pixel (raster y grows down)
        const int sx = int(std::floor((s.x - 10.0f) * 8.0f));
        const int sy = int(std::floor((21.0f - s.y) * 8.0f));
        ASSERT_TRUE(sx >= 0 && sx < 8 && sy >= 0 && sy < 8);
        EXPECT_EQ(s.mask, deep::subpixelBit(sx, sy));
    }
}

TEST(SamplePattern, TimesAndLensPointsAreStratified) {
    const SamplePattern p(16, 3, 0.25, 0.75);
    std::set<int> timeStrata;
    for (int r = 0; r < 16; ++r) {
        const CameraSample s = p.sample(0, 0, r);
        ASSERT_TRUE(s.time >= 0.25f && s.time < 0.75f);
        timeStrata.insert(int((s.time - 0.25f) / 0.5f * 16.0f));
        EXPECT_LE(s.lensX * s.lensX + s.lensY * s.lensY, 1.0f + 1e-6f);
    }
    EXPECT_EQ(timeStrata.size(), 16u); // one sample in each sixteenth of the shutter
}

TEST(SamplePattern, DependsOnlyOnSeedPixelAndRay) {
    const SamplePattern a(64, 9, 0, 1), b(64, 9, 0, 1), c(64, 10, 0, 1);
    EXPECT_EQ(a.sample(4, 4, 17).x, b.sample(4, 4, 17).x);
    EXPECT_EQ(a.sample(4, 4, 17).time, b.sample(4, 4, 17).time);
    EXPECT_NE(a.sample(4, 4, 17).x, c.sample(4, 4, 17).x);
}

} // namespace
} // namespace render
