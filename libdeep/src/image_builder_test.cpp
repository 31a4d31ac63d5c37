#include <deep/error.h>
#include <deep/image_builder.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <atomic>
#include <string>

using namespace deep;
using deeptest::box;
using deeptest::channel;

namespace {

std::vector<Channel> channels() {
    return {channel("R"), channel("A"), channel("id", ChannelType::Uint)};
}

// Copies `src` row block by row block through the builder.
DeepImage rebuild(const DeepImage& src, int rowsPerBlock, int threads) {
    BuildOptions o;
    o.rowsPerBlock = rowsPerBlock;
    o.threads = threads;
    return buildImage(
        src,
        [&](int y0, int y1, SampleBlock& block) {
            for (int y = y0; y < y1; ++y)
                for (int x = src.dataWindow().min.x; x <= src.dataWindow().max.x; ++x) {
                    const SampleRange r = src.samples(x, y);
                    for (std::size_t i = r.begin; i < r.end(); ++i) block.addSample(src, i);
                    block.endPixel();
                }
        },
        o);
}

} // namespace

TEST(ImageBuilder, BlocksAssembleToTheSameBitsForAnyBlockSizeAndThreadCount) {
    const DeepImage src = deeptest::randomImage(box(-3, 5, 40, 31), channels(), 7, 6);
    ASSERT_GT(src.sampleCount(), 1000u);
    for (int rows : {1, 3, 8, 1000})
        for (int threads : {1, 2})
            EXPECT_EQ(deeptest::bitDifference(rebuild(src, rows, threads), src), "")
                << rows << " rows a block, " << threads << " threads";
}

TEST(ImageBuilder, UnsetValueColumnsReadAsZeroAndUintColumnsAreKept) {
    DeepImage shape(box(0, 0, 1, 0), channels());
    const DeepImage out = buildImage(shape, [](int, int, SampleBlock& b) {
        const std::size_t i = b.addSample(1.0f, 2.0f, 0x0F, kFlagHardSurface);
        b.uintValues[2][i] = 0xDEADBEEFu;
        b.endPixel();
        b.addSample(3.0f, 3.0f, 0, 0);
        b.addSample(4.0f, 4.0f, 0, 0);
        b.floatValues[1][1] = 0.5f;
        b.endPixel();
    });
    ASSERT_EQ(out.sampleCount(0), 1u);
    ASSERT_EQ(out.sampleCount(1), 2u);
    EXPECT_EQ(out.zFront()[0], 1.0f);
    EXPECT_EQ(out.zBack()[0], 2.0f);
    EXPECT_EQ(out.masks()[0], Mask(0x0F));
    EXPECT_EQ(out.flags()[0], kFlagHardSurface);
    EXPECT_EQ(out.uintData(2)[0], 0xDEADBEEFu);
    EXPECT_EQ(out.channelData(0)[0], 0.0f);
    EXPECT_EQ(out.channelData(1)[1], 0.5f); // the first sample of pixel 1
    EXPECT_EQ(out.channelData(1)[2], 0.0f);
    EXPECT_EQ(out.uintData(2)[2], 0u);
    EXPECT_TRUE(out.hasMasks()); // a sample has a mask
}

TEST(ImageBuilder, HasMasksOnlyWhenTheShapeHasOrASampleCarriesMaskOrFlags) {
    const DeepImage shape(box(0, 0, 0, 0), channels());
    auto one = [&](Mask m, Flags f) {
        return buildImage(shape, [&](int, int, SampleBlock& b) {
            b.addSample(1, 1, m, f);
            b.endPixel();
        });
    };
    EXPECT_FALSE(one(0, 0).hasMasks());
    EXPECT_TRUE(one(1, 0).hasMasks());
    EXPECT_TRUE(one(0, kFlagMatte).hasMasks());
    DeepImage masked = shape;
    masked.setHasMasks(true);
    EXPECT_TRUE(buildImage(masked, [](int, int, SampleBlock& b) { b.endPixel(); }).hasMasks());
}

TEST(ImageBuilder, KeepsTheShapesWindowsHeaderAndFacts) {
    DeepImage shape(box(2, 3, 4, 5), box(0, 0, 9, 9), channels());
    shape.setHasZBack(true);
    shape.setState(DeepState::Tidy);
    shape.header().insert("owner", Imf::StringAttribute("builder test"));
    const DeepImage out = rebuild(shape, 2, 0);
    EXPECT_EQ(out.dataWindow(), shape.dataWindow());
    EXPECT_EQ(out.displayWindow(), shape.displayWindow());
    EXPECT_TRUE(out.hasZBack());
    EXPECT_EQ(out.state(), DeepState::Tidy);
    EXPECT_EQ(out.header().typedAttribute<Imf::StringAttribute>("owner").value(), "builder test");
}

TEST(ImageBuilder, ABlockThatEndsTheWrongNumberOfPixelsIsAnError) {
    const DeepImage shape(box(0, 0, 3, 3), channels());
    try {
        buildImage(shape, [](int, int, SampleBlock& b) { b.endPixel(); });
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("ended 1 pixels, not 16"), std::string::npos)
            << e.what();
    }
    SampleBlock short1(channels());
    short1.endPixel();
    EXPECT_THROW(assembleImage(shape, {short1}), Error);
    EXPECT_THROW(rebuild(shape, 0, 1), Error);
}

TEST(ImageBuilder, ProgressCountsEveryBlockAndFalseCancels) {
    const DeepImage src = deeptest::randomImage(box(0, 0, 9, 19), channels(), 3, 3);
    std::atomic<std::size_t> calls{0}, last{0};
    BuildOptions o;
    o.rowsPerBlock = 3;
    o.progress = [&](std::size_t done, std::size_t total) {
        EXPECT_EQ(total, 7u);
        ++calls;
        last = done;
        return true;
    };
    auto copy = [&](int y0, int y1, SampleBlock& block) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < 10; ++x) {
                const SampleRange r = src.samples(x, y);
                for (std::size_t i = r.begin; i < r.end(); ++i) block.addSample(src, i);
                block.endPixel();
            }
    };
    EXPECT_EQ(deeptest::bitDifference(buildImage(src, copy, o), src), "");
    EXPECT_EQ(calls, 7u);
    EXPECT_EQ(last, 7u);

    calls = 0;
    o.threads = 1;
    o.operation = "copy";
    o.progress = [&](std::size_t, std::size_t) { return ++calls < 2; };
    try {
        buildImage(src, copy, o);
        FAIL() << "not cancelled";
    } catch (const Cancelled& e) {
        EXPECT_STREQ(e.what(), "copy: cancelled");
    }
    EXPECT_EQ(calls, 2u); // one thread: no block after the one that cancelled
}

// Pixels dealt in runs of `run` to two blocks in turn (as two threads would take them), then
// assembled from the runs' slices.
TEST(ImageBuilder, SlicesOfInterleavedRunsAssembleToTheImageAndReuseTheTarget) {
    const DeepImage src = deeptest::randomImage(box(-3, 5, 40, 31), channels(), 7, 6);
    ASSERT_GT(src.sampleCount(), 1000u);
    for (std::size_t run : {1u, 7u, 64u}) {
        std::vector<SampleBlock> blocks(2, SampleBlock(src.channels()));
        std::vector<BlockSlice> slices;
        for (std::size_t p = 0, k = 0; p < src.pixelCount(); p += run, ++k) {
            SampleBlock& b = blocks[k % 2];
            const std::size_t end = std::min(src.pixelCount(), p + run);
            slices.push_back({&b, b.pixelCount(), end - p, b.sampleCount()});
            for (std::size_t q = p; q < end; ++q) {
                const SampleRange r = src.samples(q);
                for (std::size_t i = r.begin; i < r.end(); ++i) b.addSample(src, i);
                b.endPixel();
            }
        }
        EXPECT_EQ(deeptest::bitDifference(assembleSlices(src, slices), src), "") << run;
        // Into an image that held more samples and other values: every value is overwritten.
        DeepImage reused = deeptest::randomImage(box(0, 0, 60, 40), channels(), 9, 12);
        ASSERT_GT(reused.sampleCount(), src.sampleCount());
        assembleSlices(src, slices, reused, {2, {}});
        EXPECT_EQ(deeptest::bitDifference(reused, src), "") << run;
        EXPECT_EQ(reused.dataWindow(), src.dataWindow());
    }
    // A slice past its block's pixels is an error, not a read out of bounds.
    SampleBlock one(src.channels());
    one.endPixel();
    EXPECT_THROW(assembleSlices(DeepImage(box(0, 0, 1, 0), channels()), {{&one, 0, 2, 0}}), Error);
}
