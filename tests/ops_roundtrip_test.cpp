// Every image operation on OpenDCX's random file (masks stored as NaN and denormal patterns,
// three of them signalling NaNs): masks and flags stay bit-exact wherever the operation does not
// change them, in memory and after writing the result and reading it back.
#include "compare.h"
#include "test_data.h"

#include <deep/coverage.h>
#include <deep/crop.h>
#include <deep/exr_io.h>
#include <deep/flag_edit.h>
#include <deep/merge.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

using namespace deep;

namespace {

DeepImage dcxRandom() {
    DeepImage image = readDeepImage(deeptest::sharedData("opendcx/dcx_random.exr"));
    EXPECT_TRUE(image.hasMasks());
    EXPECT_EQ(image.sampleCount(), 3060u);
    return image;
}

using Tag = std::pair<Mask, Flags>;

std::vector<Tag> tags(const DeepImage& image, std::size_t p) {
    std::vector<Tag> t;
    const SampleRange s = image.samples(p);
    for (std::size_t i = s.begin; i < s.end(); ++i)
        t.push_back({image.masks()[i], image.flags()[i]});
    return t;
}

// `sub` is a subsequence of `all`.
bool subsequence(const std::vector<Tag>& sub, const std::vector<Tag>& all) {
    std::size_t k = 0;
    for (const Tag& t : all)
        if (k < sub.size() && sub[k] == t) ++k;
    return k == sub.size();
}

// Writing and reading back gives the same bits.
void expectFileRoundTrip(const DeepImage& image, const std::string& what) {
    const std::string path = deeptest::scratchDir("ops_roundtrip_" + what) + "/out.exr";
    writeDeepImage(path, image);
    EXPECT_EQ(deeptest::bitDifference(readDeepImage(path), image), "") << what;
}

} // namespace

TEST(OpsRoundTrip, CropBoxKeepsMaskBits) {
    const DeepImage image = dcxRandom();
    EXPECT_EQ(deeptest::bitDifference(cropBox(image, image.dataWindow()), image), "");
    const DeepImage out = cropBox(image, Box2i({3, 5}, {29, 30}));
    for (int y = 5; y <= 30; ++y)
        for (int x = 3; x <= 29; ++x)
            EXPECT_EQ(tags(out, out.pixelIndex(x, y)), tags(image, image.pixelIndex(x, y)));
    expectFileRoundTrip(out, "crop_box");
}

TEST(OpsRoundTrip, CropDepthKeepsMaskBits) {
    const DeepImage image = dcxRandom();
    const float inf = std::numeric_limits<float>::infinity();
    EXPECT_EQ(deeptest::bitDifference(cropDepth(image, -inf, inf), image), "");
    EXPECT_EQ(deeptest::bitDifference(cropDepth(image, 20, 30, {true}), image), "");
    for (bool outside : {false, true}) {
        const DeepImage out = cropDepth(image, 3.0f, 6.5f, {outside});
        EXPECT_GT(out.sampleCount(), 0u);
        for (std::size_t p = 0; p < image.pixelCount(); ++p) {
            std::vector<Tag> in = tags(image, p);
            if (outside) { // a straddling sample can come out twice
                std::vector<Tag> twice;
                for (const Tag& t : in) twice.insert(twice.end(), {t, t});
                in = twice;
            }
            EXPECT_TRUE(subsequence(tags(out, p), in)) << "pixel " << p;
        }
        expectFileRoundTrip(out, outside ? "zrange_outside" : "zrange");
    }
}

TEST(OpsRoundTrip, FlagEditsTouchOnlyTheirBit) {
    const DeepImage image = dcxRandom();
    DeepImage edited = image;
    setMatte(edited, true);
    setHardSurface(edited, false, {SampleSelection::byDepth(2, 5)});
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        EXPECT_EQ(edited.masks()[i], image.masks()[i]);
        EXPECT_EQ(edited.flags()[i] | kFlagHardSurface,
                  image.flags()[i] | kFlagHardSurface | kFlagMatte);
    }
    expectFileRoundTrip(edited, "flags");
    // Putting the two bits back as they were restores every bit.
    for (std::size_t i = 0; i < image.sampleCount(); ++i) edited.flags()[i] = image.flags()[i];
    EXPECT_EQ(deeptest::bitDifference(edited, image), "");
}

TEST(OpsRoundTrip, CoverageKeepsMaskBits) {
    const DeepImage image = dcxRandom();
    DeepImage edited = image;
    premultiplyCoverage(edited);
    expectFileRoundTrip(edited, "premult");
    unpremultiplyCoverage(edited);
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        EXPECT_EQ(edited.masks()[i], image.masks()[i]);
        EXPECT_EQ(edited.flags()[i], image.flags()[i]);
    }
}

TEST(OpsRoundTrip, MergeKeepsMaskBits) {
    const DeepImage image = dcxRandom();
    const DeepImage twice = merge({&image, &image});
    EXPECT_EQ(twice.sampleCount(), 2 * image.sampleCount());
    for (std::size_t p = 0; p < image.pixelCount(); ++p) {
        std::vector<Tag> in = tags(image, p), out = tags(twice, p);
        in.insert(in.end(), in.begin(), in.end());
        std::sort(in.begin(), in.end());
        std::sort(out.begin(), out.end());
        EXPECT_EQ(out, in) << "pixel " << p;
    }
    expectFileRoundTrip(twice, "merge");
}
