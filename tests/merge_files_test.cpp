// merge() on real files: the three Weta passes in every order, and against oiiotool --deepmerge.
#include "compare.h"
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/merge.h>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace deep;

namespace {

std::vector<DeepImage> wetaPasses() {
    std::vector<DeepImage> passes;
    for (const char* name : {"Balls", "Leaves", "Trunks"})
        passes.push_back(readDeepImage(
            deeptest::sharedData(std::string("openexr-images/LowResLeftView_") + name + ".exr")));
    return passes;
}

// One sample as oiiotool's output and ours are compared: depth and the four values.
struct Rgbaz {
    float z, r, g, b, a;
};

std::vector<Rgbaz> pixelSamples(const DeepImage& image, int x, int y) {
    std::vector<Rgbaz> out;
    if (!image.contains(x, y)) return out;
    const int r = image.findChannel("R"), g = image.findChannel("G"), b = image.findChannel("B"),
              a = image.findChannel("A");
    const SampleRange s = image.samples(x, y);
    for (std::size_t i = s.begin; i < s.end(); ++i)
        out.push_back({image.zFront()[i], image.channelData(r)[i], image.channelData(g)[i],
                       image.channelData(b)[i], image.channelData(a)[i]});
    return out;
}

bool closeHalf(float a, float b) {
    return std::fabs(a - b) <= 1e-3f * std::max(std::fabs(a), std::fabs(b)) + 1e-4f;
}

} // namespace

TEST(MergeFiles, WetaPassesInEveryOrderGiveTheSameBits) {
    const std::vector<DeepImage> passes = wetaPasses();
    std::vector<const DeepImage*> order = {&passes[0], &passes[1], &passes[2]};
    const DeepImage reference = merge(order);
    EXPECT_EQ(reference.sampleCount(),
              passes[0].sampleCount() + passes[1].sampleCount() + passes[2].sampleCount());
    EXPECT_EQ(reference.dataWindow(), Box2i({0, 0}, {1023, 575}));
    std::sort(order.begin(), order.end());
    int orders = 0;
    do {
        EXPECT_EQ(deeptest::bitDifference(merge(order), reference), "");
        ++orders;
    } while (std::next_permutation(order.begin(), order.end()));
    EXPECT_EQ(orders, 6);
}

// oiiotool's --deepmerge (ImageBufAlgo::deep_merge, occlusion culling on) is not a plain union.
// Observed on these files: where both sides of a merge have samples in a pixel, samples of the
// same depth are combined into one (alpha 1 - (1 - a1)(1 - a2), DeepData::merge_overlaps), and
// samples behind an opaque one are dropped (DeepData::occlusion_cull); where only one side has
// samples, its samples are copied as they are, coincident ones included. Ours keeps every sample.
// So, per pixel: with the same count, the same samples (depth exactly, values to half precision);
// with fewer, every one of oiiotool's depths is one of ours and the composite alpha is the same.
TEST(MergeFiles, AgreesWithOiiotoolDeepmergeWhereComparable) {
    if (std::system("oiiotool --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no oiiotool";
    const std::string dir = deeptest::scratchDir("merge_oiio");
    const std::string base = deeptest::sharedData("openexr-images/LowResLeftView_");
    const std::string out = dir + "/oiio_merged.exr";
    const std::string cmd = "oiiotool " + base + "Balls.exr " + base + "Leaves.exr --deepmerge " +
                            base + "Trunks.exr --deepmerge -o " + out;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const DeepImage theirs = readDeepImage(out);
    const std::vector<DeepImage> passes = wetaPasses();
    const DeepImage ours = merge({&passes[0], &passes[1], &passes[2]});
    ASSERT_EQ(theirs.dataWindow(), ours.dataWindow());

    std::size_t same = 0, fewer = 0, opaqueCut = 0, coincident = 0;
    auto byDepthThenAlpha = [](const Rgbaz& a, const Rgbaz& b) {
        return a.z < b.z || (a.z == b.z && a.a < b.a);
    };
    for (int y = ours.dataWindow().min.y; y <= ours.dataWindow().max.y; ++y)
        for (int x = ours.dataWindow().min.x; x <= ours.dataWindow().max.x; ++x) {
            std::vector<Rgbaz> mine = pixelSamples(ours, x, y), oiio = pixelSamples(theirs, x, y);
            ASSERT_LE(oiio.size(), mine.size()) << "pixel " << x << "," << y;
            std::sort(mine.begin(), mine.end(), byDepthThenAlpha);
            std::sort(oiio.begin(), oiio.end(), byDepthThenAlpha);
            if (oiio.size() == mine.size()) {
                ++same;
                for (std::size_t k = 0; k < mine.size(); ++k) {
                    ASSERT_EQ(oiio[k].z, mine[k].z) << "pixel " << x << "," << y << " sample " << k;
                    ASSERT_TRUE(closeHalf(oiio[k].r, mine[k].r) &&
                                closeHalf(oiio[k].g, mine[k].g) &&
                                closeHalf(oiio[k].b, mine[k].b) && closeHalf(oiio[k].a, mine[k].a))
                        << "pixel " << x << "," << y << " sample " << k;
                }
                continue;
            }
            ++fewer;
            double alphaMine = 0, alphaOiio = 0;
            bool opaque = false, shared = false;
            for (std::size_t k = 0; k < mine.size(); ++k) {
                alphaMine += (1 - alphaMine) * mine[k].a;
                opaque |= mine[k].a >= 1 && k + 1 < mine.size();
                shared |= k > 0 && mine[k].z == mine[k - 1].z;
            }
            for (const Rgbaz& s : oiio) {
                alphaOiio += (1 - alphaOiio) * s.a;
                EXPECT_TRUE(std::any_of(mine.begin(), mine.end(),
                                        [&](const Rgbaz& m) { return m.z == s.z; }))
                    << "pixel " << x << "," << y << ": oiiotool has a depth we do not: " << s.z;
            }
            ASSERT_TRUE(closeHalf(float(alphaMine), float(alphaOiio))) << "pixel " << x << "," << y;
            ASSERT_TRUE(opaque || shared)
                << "pixel " << x << "," << y << ": fewer samples for no reason";
            opaqueCut += opaque;
            coincident += shared;
        }
    std::printf(
        "[ oiio     ] pixels with the same samples %zu; with fewer %zu (behind an opaque sample "
        "%zu, coincident depths %zu); samples ours %zu, oiiotool %zu\n",
        same, fewer, opaqueCut, coincident, ours.sampleCount(), theirs.sampleCount());
    EXPECT_GT(same, 100000u);
}

// The issue's check: merging the passes and flattening matches oiiotool's merge + flatten to half
// precision. OpenImageIO's flatten composites with "over" and so needs tidy input; its merge
// leaves coincident samples of a single input as they are, so they are combined first
// (DeepData::merge_overlaps), as OpenEXR's merge rule (and our flatten) treats them.
TEST(MergeFiles, FlattenedMergeMatchesOiiotool) {
    if (std::system("oiiotool --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no oiiotool";
    const std::string dir = deeptest::scratchDir("merge_oiio_flat");
    const std::string base = deeptest::sharedData("openexr-images/LowResLeftView_");
    const std::string out = dir + "/oiio_merged.exr";
    const std::string cmd = "oiiotool " + base + "Balls.exr " + base + "Leaves.exr --deepmerge " +
                            base + "Trunks.exr --deepmerge -o " + out;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const std::vector<DeepImage> passes = wetaPasses();
    FlattenOptions fo;
    fo.depth = false;
    const FlatImage ours = flatten(merge({&passes[0], &passes[1], &passes[2]}), fo);

    OIIO::ImageBuf deepBuf(out);
    ASSERT_TRUE(deepBuf.read(0, 0, true, OIIO::TypeFloat)) << deepBuf.geterror();
    OIIO::DeepData& dd = *deepBuf.deepdata();
    for (OIIO::imagesize_t p = 0; p < dd.pixels(); ++p) dd.merge_overlaps(int64_t(p));
    const OIIO::ImageBuf theirs = OIIO::ImageBufAlgo::flatten(deepBuf);
    ASSERT_FALSE(theirs.has_error()) << theirs.geterror();
    const OIIO::ImageSpec& spec = theirs.spec();
    ASSERT_EQ(spec.width, ours.width());
    for (const char* name : {"R", "G", "B", "A"}) {
        const int c = ours.findChannel(name), tc = spec.channelindex(name);
        ASSERT_GE(c, 0);
        ASSERT_GE(tc, 0);
        double maxDiff = 0;
        for (int y = 0; y < ours.height(); ++y)
            for (int x = 0; x < ours.width(); ++x) {
                const float a = ours.at(c, x, y),
                            b = theirs.getchannel(spec.x + x, spec.y + y, 0, tc);
                maxDiff = std::max(maxDiff, double(std::fabs(a - b)));
                ASSERT_NEAR(a, b, 1e-3 * std::max(std::fabs(a), std::fabs(b)) + 2e-4)
                    << name << " pixel " << x << "," << y;
            }
        std::printf("[ oiio     ] flattened merge %s max difference %.3g\n", name, maxDiff);
    }
}
