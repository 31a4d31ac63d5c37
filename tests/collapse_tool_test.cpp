// exrdeepcollapse streams its input block by block (deep/stream_ops.h): its output file is, byte
// for byte, collapse() of the whole image written with writeDeepImage, and the figures it prints
// are those of the whole image, on real files and on a generated fog frame, each larger than the
// first block.
#include "test_data.h"

#include <deep/collapse.h>
#include <deep/crop.h>
#include <deep/exr_io.h>
#include <deep/flatten_difference.h>
#include <deep/stream_ops.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace deep;

namespace {

std::string fileBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every subpixel ray crosses 3 or 4 consecutive log volumes whose fronts are jittered per ray, so
// the rays of a pixel overlap in depth (the volume bins engage at K = 16). HALF RGBA.
DeepImage fogFrame(int width, int height) {
    std::vector<Channel> channels;
    for (const char* n : {"R", "G", "B", "A"})
        channels.push_back({n, ChannelType::Half, ChannelRole::Color, -1});
    DeepImage image(Box2i({0, 0}, {width - 1, height - 1}), channels);
    auto segments = [](int x, int y, int r) { return 3 + (x * 7 + y * 13 + r * 5) % 3 / 2; };
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int r = 0; r < 64; ++r) counts[image.pixelIndex(x, y)] += segments(x, y, r);
    image.setSampleCounts(counts);
    image.setHasMasks(true);
    std::size_t i = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int r = 0; r < 64; ++r) {
                float z = 1.0f + 0.3f * float((x * 31 + y * 17 + r * 29) % 64) / 64.0f;
                const float density = 0.25f + 0.1f * std::sin(float(x + y) / 9.0f);
                for (int k = 0; k < segments(x, y, r); ++k, ++i) {
                    const float length = 0.4f + 0.05f * float((r + k * 3) % 7);
                    const float a = 1.0f - std::exp(-density * length);
                    image.zFront()[i] = z;
                    image.zBack()[i] = z + length;
                    image.masks()[i] = Mask(1) << r;
                    image.flags()[i] = kFlagsNone;
                    image.channelData(0)[i] = a * 0.7f;
                    image.channelData(1)[i] = a * 0.75f;
                    image.channelData(2)[i] = a * 0.8f;
                    image.channelData(3)[i] = a;
                    z += length;
                }
            }
    return image;
}

// What the tool prints for `in` collapsed to `out` with `stats` (its first and third lines).
std::string expectedFigures(const DeepImage& in, const DeepImage& out, const CollapseStats& stats) {
    const FlattenDifference d = flattenDifference(in, out);
    char line[512];
    std::snprintf(line, sizeof line,
                  "samples:         %llu -> %llu (%.1f%%)\n"
                  "flattened error: max %.6g, mean %.6g, 99th percentile %.6g (%zu of %zu pixels "
                  "changed)\n",
                  (unsigned long long)stats.inputSamples, (unsigned long long)stats.outputSamples,
                  100.0 * double(stats.outputSamples) / double(stats.inputSamples), d.max, d.mean,
                  d.p99, d.differingPixels, d.pixels);
    return line;
}

std::string printedFigures(const std::string& path) {
    std::ifstream in(path);
    std::string line, kept;
    while (std::getline(in, line))
        if (line.rfind("samples:", 0) == 0 || line.rfind("flattened error:", 0) == 0)
            kept += line + "\n";
    return kept;
}

} // namespace

TEST(CollapseTool, StreamedOutputIsTheWholeImageCollapsed) {
    const std::string tool = std::string(DEEP_BIN_DIR) + "/exrdeepcollapse";
    if (!std::filesystem::exists(tool)) GTEST_SKIP() << "exrdeepcollapse not built";
    const std::string dir = deeptest::scratchDir("collapse_tool");
    const std::string fog = dir + "/fog.exr";
    writeDeepImage(fog, fogFrame(40, 32));
    // sample1 (Arnold) has ZBack and streams with every preset; Balls has none, so the tool
    // reads it whole when merging points can make volumes (the recommended preset).
    const std::string arnold = deeptest::sharedData("exrflatten/sample1.exr");
    const std::string balls = deeptest::sharedData("openexr-images/LowResLeftView_Balls.exr");
    for (const std::string& input : {arnold, balls, fog}) {
        const DeepImage image = readDeepImage(input);
        // The pipeline's first block aims at an eighth of the block target (row_pipeline.cpp).
        ASSERT_GT(image.sampleCount(), StreamOptions{}.blockSamples / 8) << input;
        for (const bool recommended : {false, true}) {
            SCOPED_TRACE(input + (recommended ? " recommended" : " exact"));
            const CollapseOptions co =
                recommended ? CollapseOptions::recommended() : CollapseOptions::exact();
            CollapseStats stats;
            const DeepImage collapsed = collapse(image, co, &stats);
            WriteOptions wo;
            wo.keepCompression = true;
            const std::string whole = dir + "/whole.exr", streamed = dir + "/streamed.exr";
            writeDeepImage(whole, collapsed, wo);
            const std::string command =
                tool + " " + input + " -o " + streamed + " --force -q --threads 2" +
                (recommended ? " --preset recommended" : "") + " > " + dir + "/out.txt";
            ASSERT_EQ(std::system(command.c_str()), 0) << command;
            const std::string a = fileBytes(whole), b = fileBytes(streamed);
            EXPECT_GT(a.size(), 0u);
            EXPECT_TRUE(a == b) << a.size() << " bytes against " << b.size();
            EXPECT_EQ(printedFigures(dir + "/out.txt"), expectedFigures(image, collapsed, stats));
            if (recommended) EXPECT_LT(stats.outputSamples, stats.inputSamples);
        }
    }
}

// Blocks of rows summarised in order give flattenDifference() of the whole image.
TEST(CollapseTool, FlattenDifferencesOfBlocksAreTheWholeImages) {
    const DeepImage image = fogFrame(12, 9);
    const DeepImage collapsed = collapse(image, CollapseOptions::recommended());
    const FlattenDifference whole = flattenDifference(image, collapsed);
    std::vector<double> errors;
    std::vector<std::string> channels;
    for (int y0 = 0; y0 < 9; y0 += 4) {
        const Box2i rows({0, y0}, {11, std::min(y0 + 3, 8)});
        channels =
            appendFlattenDifferences(cropBox(image, rows), cropBox(collapsed, rows), {}, errors);
    }
    const FlattenDifference blocks = summarizeFlattenDifferences(errors, channels);
    EXPECT_GT(whole.max, 0.0);
    EXPECT_EQ(blocks.max, whole.max);
    EXPECT_EQ(blocks.mean, whole.mean);
    EXPECT_EQ(blocks.p99, whole.p99);
    EXPECT_EQ(blocks.pixels, whole.pixels);
    EXPECT_EQ(blocks.differingPixels, whole.differingPixels);
    EXPECT_EQ(blocks.channels, whole.channels);
}
