// The streamed path (deep_stream.h, stream_ops.h) against the whole-image one on real files:
// blocks read, flattened, merged and held out a few rows at a time give the same bits, and the
// files written block by block are byte for byte the files written whole.
#include "test_data.h"

#include <deep/crop.h>
#include <deep/deep_stream.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flag_edit.h>
#include <deep/flat_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/pixel_filter.h>
#include <deep/stream_ops.h>
#include <deep/tidy.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

using namespace deep;

namespace {

template <typename T>
bool sameBits(const T* a, const T* b, std::size_t n) {
    return n == 0 || std::memcmp(a, b, n * sizeof(T)) == 0;
}

// `block` holds exactly the rows of `whole` its data window names, bit for bit.
::testing::AssertionResult holdsRows(const DeepImage& whole, const DeepImage& block) {
    const Box2i& w = block.dataWindow();
    if (w.min.x != whole.dataWindow().min.x || w.max.x != whole.dataWindow().max.x)
        return ::testing::AssertionFailure() << "columns differ";
    if (block.channelCount() != whole.channelCount())
        return ::testing::AssertionFailure() << "channels differ";
    const std::size_t first = whole.pixelIndex(w.min.x, w.min.y);
    for (std::size_t p = 0; p < block.pixelCount(); ++p)
        if (block.sampleCount(p) != whole.sampleCount(first + p))
            return ::testing::AssertionFailure() << "count of pixel " << p << " differs";
    const std::size_t at = whole.sampleOffset(first), n = block.sampleCount();
    bool same = sameBits(block.zFront(), whole.zFront() + at, n) &&
                sameBits(block.zBack(), whole.zBack() + at, n) &&
                sameBits(block.masks(), whole.masks() + at, n) &&
                sameBits(block.flags(), whole.flags() + at, n);
    for (int c = 0; same && c < block.channelCount(); ++c)
        same = block.channels()[std::size_t(c)].type == ChannelType::Uint
                   ? sameBits(block.uintData(c), whole.uintData(c) + at, n)
                   : sameBits(block.channelData(c), whole.channelData(c) + at, n);
    if (!same) return ::testing::AssertionFailure() << "sample values differ";
    if (block.hasZ() != whole.hasZ() || block.hasZBack() != whole.hasZBack() ||
        block.hasMasks() != whole.hasMasks())
        return ::testing::AssertionFailure() << "flags differ";
    return ::testing::AssertionSuccess();
}

::testing::AssertionResult sameFlat(const FlatImage& a, const FlatImage& b) {
    if (a.dataWindow() != b.dataWindow() || a.channelNames() != b.channelNames())
        return ::testing::AssertionFailure() << "windows or channels differ";
    const std::size_t n = std::size_t(a.width()) * std::size_t(a.height());
    for (int c = 0; c < int(a.channelNames().size()); ++c)
        if (!sameBits(a.plane(c), b.plane(c), n))
            return ::testing::AssertionFailure()
                   << "channel " << a.channelNames()[std::size_t(c)] << " differs";
    return ::testing::AssertionSuccess();
}

std::string bytesOf(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

StreamOptions smallBlocks(std::uint64_t samples) {
    StreamOptions o;
    o.blockSamples = samples;
    return o;
}

std::string weta(const char* name) {
    return deeptest::sharedData(std::string("openexr-images/LowResLeftView_") + name + ".exr");
}

} // namespace

// Every good shared part read in blocks of 7 rows (cutting through tiles) holds the whole image's
// bits; so does one read as one block.
TEST(StreamRead, BlocksOfEveryGoodPartHoldTheWholeImagesBits) {
    int parts = 0, tiled = 0;
    for (const deeptest::DeepPart& part : deeptest::goodDeepParts()) {
        ReadOptions ro;
        ro.part = part.part;
        DeepImage whole;
        try {
            whole = readDeepImage(part.file, ro);
        } catch (const Error&) {
            continue; // files readDeepImage refuses are the damaged-file tests' business
        }
        DeepRowReader reader(part.file, ro);
        EXPECT_EQ(reader.sampleCount(), whole.sampleCount()) << part.file;
        tiled += reader.chunkRows() > 1;
        DeepImage block; // one image reused for every block
        const Box2i& w = reader.dataWindow();
        for (int y = w.min.y; y <= w.max.y; y += 7) {
            const int y1 = std::min(w.max.y, y + 6);
            reader.readRows(y, y1, block);
            ASSERT_EQ(block.dataWindow(), Box2i(Imath::V2i(w.min.x, y), Imath::V2i(w.max.x, y1)));
            ASSERT_TRUE(holdsRows(whole, block)) << part.file << " rows " << y << "-" << y1;
            EXPECT_EQ(reader.sampleCount(y, y1), block.sampleCount());
        }
        ++parts;
    }
    EXPECT_GT(parts, 10);
    EXPECT_GT(tiled, 0) << "no tiled part among the shared files: the tile path went untested";
}

TEST(StreamRead, RowsOutsideTheWindowAreRefusedNamingTheFile) {
    DeepRowReader reader(weta("Balls"));
    DeepImage block;
    const Box2i& w = reader.dataWindow();
    try {
        reader.readRows(w.max.y, w.max.y + 1, block);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("LowResLeftView_Balls.exr: part 0: rows"),
                  std::string::npos)
            << e.what();
    }
}

// Flatten streamed in blocks of a few thousand samples, box and Gaussian (whose reach crosses
// block edges), gives flatten()'s bits and its repair counts.
TEST(StreamFlatten, SameBitsAsTheWholeImageWithAndWithoutAFilter) {
    const std::vector<std::string> files = {
        weta("Leaves"), deeptest::sharedData("opendcx/dcx_random.exr"),
        deeptest::sharedData("openexr-images/LeftView_Trunks.exr")};
    for (const std::string& file : files) {
        const DeepImage whole = readDeepImage(file);
        for (PixelFilter filter : {PixelFilter::Box, PixelFilter::Gaussian}) {
            FlattenOptions fo;
            fo.filter = filter;
            FlattenStats wholeStats, streamStats;
            const FlatImage expected = flatten(whole, fo, &wholeStats);
            DeepRowReader reader(file);
            StreamReport report;
            const FlatImage got = flattenFile(reader, fo, smallBlocks(reader.sampleCount() / 8 + 1),
                                              &streamStats, &report);
            EXPECT_TRUE(sameFlat(expected, got)) << file << " filter " << toString(filter);
            EXPECT_GT(report.blocks, 3u) << file;
            EXPECT_EQ(streamStats.samples, wholeStats.samples) << file;
            EXPECT_EQ(streamStats.nonFiniteValues, wholeStats.nonFiniteValues) << file;
        }
    }
}

// Flatten written block by block as it goes (flattenFileTo), float and half, box and Gaussian:
// the file writeFlatImage writes for the whole image's flatten, byte for byte.
TEST(StreamFlatten, WrittenAsItGoesGivesTheWholeFlattensFile) {
    const std::string dir = deeptest::scratchDir("stream_flatten_to");
    const std::vector<std::string> files = {weta("Leaves"),
                                            deeptest::sharedData("opendcx/dcx_random.exr")};
    for (const std::string& file : files)
        for (PixelFilter filter : {PixelFilter::Box, PixelFilter::Gaussian})
            for (bool half : {false, true}) {
                FlattenOptions fo;
                fo.filter = filter;
                FlatWriteOptions wo;
                wo.half = half;
                const std::string expectedPath = dir + "/whole.exr", gotPath = dir + "/rows.exr";
                writeFlatImage(expectedPath, flatten(readDeepImage(file), fo), wo);
                DeepRowReader reader(file);
                StreamReport report;
                flattenFileTo(reader, gotPath, fo, wo, smallBlocks(reader.sampleCount() / 8 + 1),
                              nullptr, &report);
                EXPECT_GT(report.blocks, 3u) << file;
                EXPECT_TRUE(bytesOf(expectedPath) == bytesOf(gotPath))
                    << file << " filter " << toString(filter) << " half " << half;
            }
}

// The three Weta passes merged (one as a matte, and tidied) block by block write the file
// writeDeepImage writes for the whole merge, byte for byte, header state included.
TEST(StreamMerge, WetaPassesGiveTheWholeMergesFileByteForByte) {
    const std::string dir = deeptest::scratchDir("stream_merge");
    for (bool tidyResult : {false, true}) {
        std::vector<DeepImage> images;
        for (const char* n : {"Balls", "Leaves", "Trunks"})
            images.push_back(readDeepImage(weta(n)));
        setMatte(images[1], true);
        DeepImage whole = merge({&images[0], &images[1], &images[2]});
        if (tidyResult) whole = tidy(whole);
        const std::string expectedPath = dir + "/whole.exr", gotPath = dir + "/streamed.exr";
        writeDeepImage(expectedPath, whole);

        DeepRowReader a(weta("Balls")), b(weta("Leaves")), c(weta("Trunks"));
        MergeOptions mo;
        mo.tidy = tidyResult;
        const StreamReport report =
            mergeFiles({{&a, false}, {&b, true}, {&c, false}}, gotPath, mo, {}, smallBlocks(20000));
        EXPECT_GT(report.blocks, 5u);
        EXPECT_EQ(report.samplesRead,
                  images[0].sampleCount() + images[1].sampleCount() + images[2].sampleCount());
        EXPECT_EQ(report.written.state, measureState(whole).state);
        EXPECT_TRUE(bytesOf(expectedPath) == bytesOf(gotPath)) << "tidy " << tidyResult;
        EXPECT_EQ(readDeepImage(gotPath).state(), measureState(whole).state);
    }
}

// Inputs with different data windows: every block of the result spans the union's columns.
TEST(StreamMerge, InputsWithDifferentWindowsGiveTheWholeMerge) {
    const std::string dir = deeptest::scratchDir("stream_merge_windows");
    const DeepImage full = readDeepImage(weta("Trunks"));
    // The top-left and bottom-right quarters of one pass, as two files.
    auto part = [&](const Box2i& box, const std::string& path) {
        DeepImage out(box, full.displayWindow(), full.channels());
        std::vector<std::uint32_t> counts;
        for (int y = box.min.y; y <= box.max.y; ++y)
            for (int x = box.min.x; x <= box.max.x; ++x) counts.push_back(full.sampleCount(x, y));
        out.setSampleCounts(counts);
        std::size_t k = 0;
        for (int y = box.min.y; y <= box.max.y; ++y)
            for (int x = box.min.x; x <= box.max.x; ++x) {
                const SampleRange r = full.samples(x, y);
                for (std::size_t i = r.begin; i < r.end(); ++i, ++k) {
                    out.zFront()[k] = full.zFront()[i];
                    out.zBack()[k] = full.zBack()[i];
                    for (int c = 0; c < full.channelCount(); ++c)
                        out.channelData(c)[k] = full.channelData(c)[i];
                }
            }
        out.setHasZ(full.hasZ());
        writeDeepImage(path, out);
        return out;
    };
    // Overlapping boxes inside the pass's window, neither holding the other's columns or rows.
    const Box2i& w = full.dataWindow();
    const int cx = (w.min.x + w.max.x) / 2, cy = (w.min.y + w.max.y) / 2;
    const DeepImage q1 = part(Box2i(w.min, Imath::V2i(cx + 20, cy + 10)), dir + "/q1.exr");
    const DeepImage q2 = part(Box2i(Imath::V2i(cx - 30, cy - 15), w.max), dir + "/q2.exr");
    ASSERT_GT(q1.sampleCount(), 1000u);
    ASSERT_GT(q2.sampleCount(), 1000u);
    writeDeepImage(dir + "/whole.exr", merge({&q1, &q2}));
    DeepRowReader a(dir + "/q1.exr"), b(dir + "/q2.exr");
    mergeFiles({{&a, false}, {&b, false}}, dir + "/streamed.exr", {}, {}, smallBlocks(5000));
    EXPECT_TRUE(bytesOf(dir + "/whole.exr") == bytesOf(dir + "/streamed.exr"));
}

// Holdout block by block: the deep file byte for byte, and the flattened result's bits.
TEST(StreamHoldout, GivesTheWholeHoldoutsFileAndFlatten) {
    const std::string dir = deeptest::scratchDir("stream_holdout");
    const DeepImage src = readDeepImage(weta("Balls")), mask = readDeepImage(weta("Leaves"));
    const DeepImage held = holdout(src, mask);
    writeDeepImage(dir + "/whole.exr", held);
    DeepRowReader s(weta("Balls")), m(weta("Leaves"));
    holdoutFile(s, m, dir + "/streamed.exr", {}, {}, smallBlocks(8000));
    EXPECT_TRUE(bytesOf(dir + "/whole.exr") == bytesOf(dir + "/streamed.exr"));

    FlattenOptions fo;
    fo.filter = PixelFilter::Mitchell;
    DeepRowReader s2(weta("Balls")), m2(weta("Leaves"));
    EXPECT_TRUE(sameFlat(flatten(held, fo), holdoutFileFlat(s2, m2, {}, fo, smallBlocks(8000))));
}

// The writer measures the state over every block and patches it into the header.
TEST(StreamWrite, StateMeasuredOverAllBlocksAndBlocksInOrderOnly) {
    const std::string dir = deeptest::scratchDir("stream_write");
    const DeepImage tidied = tidy(readDeepImage(weta("Leaves")));
    ASSERT_EQ(measureState(tidied).state, DeepState::Tidy);
    DeepRowReader probe(weta("Leaves"));
    // Blocks of the tidy image, written through a writer: the header says tidy.
    writeDeepImage(dir + "/tidy.exr", tidied);
    DeepRowReader reader(dir + "/tidy.exr");
    const Box2i& w = reader.dataWindow();
    {
        DeepRowWriter writer(dir + "/blocks.exr", w, reader.displayWindow());
        DeepImage block;
        for (int y = w.min.y; y <= w.max.y; y += 100) {
            reader.readRows(y, std::min(w.max.y, y + 99), block);
            writer.writeRows(block);
        }
        EXPECT_EQ(writer.finish().state, DeepState::Tidy);
    }
    EXPECT_EQ(readDeepImage(dir + "/blocks.exr").state(), DeepState::Tidy);
    EXPECT_TRUE(bytesOf(dir + "/tidy.exr") == bytesOf(dir + "/blocks.exr"));

    // A block out of order, and a finish before the last row, are refused naming the file.
    DeepRowWriter writer(dir + "/bad.exr", w, reader.displayWindow());
    DeepImage block;
    reader.readRows(w.min.y + 10, w.min.y + 20, block);
    EXPECT_THROW(writer.writeRows(block), Error);
    reader.readRows(w.min.y, w.min.y + 20, block);
    writer.writeRows(block);
    try {
        writer.finish();
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("bad.exr: only 21 of"), std::string::npos) << e.what();
    }
}

// A per-pixel edit streamed (a box crop, a depth crop, a matte mark) writes the file the same
// edits on the whole image write.
TEST(StreamEdit, CropsAndFlagEditsGiveTheWholeEditsFile) {
    const std::string dir = deeptest::scratchDir("stream_edit");
    const DeepImage whole = readDeepImage(weta("Leaves"));
    const Box2i& dw = whole.dataWindow();
    const Box2i box(Imath::V2i(dw.min.x + 17, dw.min.y + 23),
                    Imath::V2i(dw.max.x - 40, dw.max.y - 9));
    DeepImage edited = cropDepth(cropBox(whole, box), 2.0f, 40.0f);
    setMatte(edited, true);
    writeDeepImage(dir + "/whole.exr", edited);

    DeepRowReader reader(weta("Leaves"));
    const BlockEdit edit = [&](DeepImage& block, DeepImage& result) {
        result = cropDepth(cropBox(block, box), 2.0f, 40.0f);
        setMatte(result, true);
    };
    const StreamReport report = editFile(reader, dir + "/streamed.exr", box, edited.dataWindow(),
                                         edit, {}, smallBlocks(4000));
    EXPECT_GT(report.blocks, 5u);
    EXPECT_TRUE(bytesOf(dir + "/whole.exr") == bytesOf(dir + "/streamed.exr"));
}

// Defocus block by block (each with the rows its footprints reach) gives the whole image's
// defocus: the flattened image bit for bit, the deep file's samples bit for bit, the same counts.
TEST(StreamDefocus, GivesTheWholeDefocusAndItsFlatten) {
    const std::string dir = deeptest::scratchDir("stream_defocus");
    // A band of 90 rows of Weta's Balls (the whole file takes seconds), and a small masked file.
    const DeepImage balls = readDeepImage(weta("Balls"));
    Box2i band = balls.dataWindow();
    band.min.y += 150;
    band.max.y = band.min.y + 89;
    writeDeepImage(dir + "/balls_band.exr", cropBox(balls, band));
    for (const std::string& file :
         {dir + "/balls_band.exr", deeptest::sharedData("opendcx/dcx_random.exr")}) {
        const DeepImage whole = readDeepImage(file);
        DefocusCamera cam;
        cam.focalLengthMm = 50;
        cam.fStop = 1.4;
        cam.focusDistance = 2.0;
        cam.sceneUnitMetres = 0.1;
        DefocusOptions o;
        o.maxRadiusPx = 2.5f; // Balls is clamped (its CoC reaches 127 px), dcx_random is not
        DefocusStats wholeStats, streamStats;
        const DeepImage expected = defocus(whole, cam, o, &wholeStats);
        DeepRowReader reader(file);
        StreamReport report;
        const std::uint64_t block = reader.sampleCount() / 10 + 1;
        const FlatImage flat =
            defocusFileFlat(reader, cam, o, {}, smallBlocks(block), &streamStats, nullptr, &report);
        EXPECT_GT(report.blocks, 3u) << file;
        EXPECT_TRUE(sameFlat(flatten(expected), flat)) << file;
        EXPECT_EQ(streamStats.inputSamples, wholeStats.inputSamples) << file;
        EXPECT_EQ(streamStats.outputSamples, wholeStats.outputSamples) << file;
        EXPECT_EQ(streamStats.lockedSamples, wholeStats.lockedSamples) << file;
        EXPECT_EQ(streamStats.volumePieces, wholeStats.volumePieces) << file;
        EXPECT_EQ(streamStats.inFocusSamples, wholeStats.inFocusSamples) << file;
        EXPECT_EQ(streamStats.clampedSamples, wholeStats.clampedSamples) << file;
        EXPECT_EQ(streamStats.maxCocPx, wholeStats.maxCocPx) << file;

        DeepRowReader again(file);
        defocusFile(again, dir + "/streamed.exr", cam, o, {}, smallBlocks(block));
        DeepImage streamed = readDeepImage(dir + "/streamed.exr");
        DeepImage want = expected;
        want.setHasZBack(true); // the streamed file always has ZBack (stream_ops.h)
        EXPECT_TRUE(holdsRows(want, streamed)) << file;
    }
}

// The byte limit bounds what a reader holds: a block of rows, not the file. A limit below the
// whole image's decoded size refuses readDeepImage but lets the rows stream, and a block over it
// is refused naming its rows.
TEST(StreamRead, TheByteLimitAppliesToEachBlock) {
    const std::string file = weta("Balls");
    ReadOptions o;
    o.limits.maxBytes = 4u << 20; // the whole part needs about 13 MB
    try {
        readDeepImage(file, o);
        ADD_FAILURE() << "the whole image was read within 4 MB";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("over the limit of 4194304 bytes"), std::string::npos)
            << e.what();
    }
    DeepRowReader reader(file, o);
    const DeepImage whole = readDeepImage(file);
    DeepImage block;
    for (int y = reader.dataWindow().min.y; y <= reader.dataWindow().max.y; y += 16) {
        reader.readRows(y, std::min(y + 15, reader.dataWindow().max.y), block);
        EXPECT_TRUE(holdsRows(whole, block)) << y;
    }
    try {
        reader.readRows(reader.dataWindow().min.y, reader.dataWindow().max.y, block);
        ADD_FAILURE() << "the whole window was read as one block within 4 MB";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).find(file), 0u) << e.what();
        EXPECT_NE(std::string(e.what()).find("over the limit of 4194304 bytes"), std::string::npos)
            << e.what();
    }
}
