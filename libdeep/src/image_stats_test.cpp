#include <deep/image_stats.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace deep;

namespace {

Box2i window(int x0, int y0, int x1, int y1) {
    return Box2i(Imath::V2i(x0, y0), Imath::V2i(x1, y1));
}

struct S {
    float zf, zb;
    Flags flags;
    Mask mask;
};

// A 3x2 image (data window origin (10, 20)) with the samples listed per pixel, row by row.
DeepImage build(const std::vector<std::vector<S>>& pixels) {
    DeepImage image(window(10, 20, 12, 21), {{"A", ChannelType::Half}});
    std::vector<std::uint32_t> counts;
    for (const auto& p : pixels) counts.push_back(std::uint32_t(p.size()));
    image.setSampleCounts(counts);
    std::size_t i = 0;
    for (const auto& p : pixels)
        for (const S& s : p) {
            image.zFront()[i] = s.zf;
            image.zBack()[i] = s.zb;
            image.flags()[i] = s.flags;
            image.masks()[i] = s.mask;
            ++i;
        }
    image.setHasMasks(true);
    return image;
}

const float kNaN = std::numeric_limits<float>::quiet_NaN();

} // namespace

TEST(ImageStats, EmptyPixelsOnly) {
    DeepImage image(window(0, 0, 1, 1), {});
    const ImageStats s = computeStats(image);
    EXPECT_EQ(s.pixels, 4u);
    EXPECT_EQ(s.samples, 0u);
    EXPECT_EQ(s.pixelsWithSamples, 0u);
    EXPECT_EQ(s.maxSamplesPerPixel, 0u);
    EXPECT_EQ(s.meanSamplesPerPixel, 0.0);
    EXPECT_EQ(s.meanSamplesPerNonEmptyPixel, 0.0);
    EXPECT_FALSE(s.hasMasks);
    EXPECT_EQ(s.measured.state, DeepState::Tidy);
    EXPECT_EQ(s.claimed, DeepState::Messy);
    for (auto n : s.maskCoverage) EXPECT_EQ(n, 0u);
}

TEST(ImageStats, KnownCountsOfEveryKind) {
    const Flags additivePartial = withPartialCount(kFlagAdditive, 5);
    DeepImage image = build({
        // (10,20): unsorted (1, 2, 0.5) but disjoint
        {{1, 1, kFlagHardSurface, 0},
         {2, 3, kFlagHardSurface | kFlagMatte, kMaskFull},
         {0.5f, 0.5f, additivePartial, kMaskLeftHalf}},
        {},                               // (11,20)
        {{5, 4, 0x10000, Mask(1) << 17}}, // (12,20): ZBack < Z, an unknown flag bit
        // (10,21): sorted, overlapping volumes
        {{1, 3, 0, 0x3}, {2, 4, 0, 0xFF}},
        {{kNaN, kNaN, kFlagMatte, 0x0123456789abcdefULL}}, // (11,21): 32 bits set
        {},                                                // (12,21)
    });
    image.setState(DeepState::Tidy); // a false claim, reported as such
    const ImageStats s = computeStats(image);
    EXPECT_EQ(s.pixels, 6u);
    EXPECT_EQ(s.samples, 7u);
    EXPECT_EQ(s.pixelsWithSamples, 4u);
    EXPECT_EQ(s.maxSamplesPerPixel, 3u);
    EXPECT_DOUBLE_EQ(s.meanSamplesPerPixel, 7.0 / 6.0);
    EXPECT_DOUBLE_EQ(s.meanSamplesPerNonEmptyPixel, 7.0 / 4.0);
    EXPECT_TRUE(s.hasMasks);

    EXPECT_EQ(s.hardSurface, 2u);
    EXPECT_EQ(s.volumetric, 5u);
    EXPECT_EQ(s.matte, 2u);
    EXPECT_EQ(s.additive, 1u);
    EXPECT_EQ(s.partialCount, 1u);
    EXPECT_EQ(s.unknownFlags, 1u);

    EXPECT_EQ(s.pointSamples, 2u);
    EXPECT_EQ(s.volumeSamples, 3u);
    EXPECT_EQ(s.badDepth, 2u);

    std::array<std::uint64_t, 65> expected{};
    expected[0] = 1;  // legacy
    expected[64] = 1; // full
    expected[32] = 2; // left half, 0x0123456789abcdef
    expected[1] = 1;
    expected[2] = 1;
    expected[8] = 1;
    EXPECT_EQ(s.maskCoverage, expected);
    EXPECT_EQ(s.legacyMasks(), 1u);
    EXPECT_EQ(s.fullMasks(), 1u);

    EXPECT_EQ(s.measured.unsortedPixels, 1u);
    EXPECT_EQ(s.measured.overlappingPixels, 1u);
    EXPECT_EQ(s.measured.state, DeepState::Messy);
    EXPECT_EQ(s.claimed, DeepState::Tidy);
}

TEST(ImageStats, TidyImageMeasuredTidyWhateverItClaims) {
    DeepImage image = build({{{1, 1, 0, 0}, {2, 2, 0, 0}}, {{3, 5, 0, 0}}, {}, {}, {}, {}});
    image.setHasMasks(false);
    const ImageStats s = computeStats(image);
    EXPECT_EQ(s.measured.state, DeepState::Tidy);
    EXPECT_EQ(s.claimed, DeepState::Messy);
    EXPECT_FALSE(s.hasMasks);
    EXPECT_EQ(s.legacyMasks(), 3u);
    EXPECT_EQ(s.volumetric, 3u);
    EXPECT_EQ(s.pointSamples, 2u);
    EXPECT_EQ(s.volumeSamples, 1u);
}

TEST(ImageStats, SameResultForAnyThreadCount) {
    DeepImage image(window(-7, 3, 392, 252), {});
    std::mt19937 rng(12345);
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (auto& c : counts) c = rng() % 5 == 0 ? rng() % 9 : 0;
    image.setSampleCounts(counts);
    std::uint64_t hard = 0, point = 0;
    std::array<std::uint64_t, 65> coverage{};
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        image.zFront()[i] = float(rng() % 100);
        image.zBack()[i] = image.zFront()[i] + float(rng() % 3);
        image.flags()[i] = Flags(rng() & 0xFF07);
        image.masks()[i] =
            (Mask(rng()) << 32 | rng()) & (rng() % 2 ? kMaskFull : Mask(rng() % 256));
        hard += image.flags()[i] & 1;
        point += image.zFront()[i] == image.zBack()[i];
        ++coverage[std::size_t(bitCount(image.masks()[i]))];
    }
    const ImageStats one = computeStats(image, {1, {}});
    EXPECT_EQ(one.samples, image.sampleCount());
    EXPECT_EQ(one.hardSurface, hard);
    EXPECT_EQ(one.pointSamples, point);
    EXPECT_EQ(one.maskCoverage, coverage);
    EXPECT_GT(one.measured.unsortedPixels, 0u);
    for (int threads : {2, 0}) {
        const ImageStats s = computeStats(image, {threads, {}});
        EXPECT_EQ(s.samples, one.samples);
        EXPECT_EQ(s.pixelsWithSamples, one.pixelsWithSamples);
        EXPECT_EQ(s.maxSamplesPerPixel, one.maxSamplesPerPixel);
        EXPECT_EQ(s.meanSamplesPerPixel, one.meanSamplesPerPixel);
        EXPECT_EQ(s.hardSurface, one.hardSurface);
        EXPECT_EQ(s.matte, one.matte);
        EXPECT_EQ(s.additive, one.additive);
        EXPECT_EQ(s.partialCount, one.partialCount);
        EXPECT_EQ(s.pointSamples, one.pointSamples);
        EXPECT_EQ(s.volumeSamples, one.volumeSamples);
        EXPECT_EQ(s.maskCoverage, one.maskCoverage);
        EXPECT_EQ(s.measured.unsortedPixels, one.measured.unsortedPixels);
        EXPECT_EQ(s.measured.overlappingPixels, one.measured.overlappingPixels);
    }
}
