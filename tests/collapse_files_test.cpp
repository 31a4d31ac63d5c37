// collapse() on files written by other software: exact by default, the limit honoured with its
// error bounded by the measured costs, and the structure collapse.h promises.
#include "collapse_fixtures.h"
#include "test_data.h"

#include <deep/collapse.h>
#include <deep/exr_io.h>
#include <deep/flatten_difference.h>

#include <gtest/gtest.h>

using namespace deep;

namespace {

class CollapseFile : public ::testing::TestWithParam<const char*> {};

// HALF channels store a merged value rounded to half (2^-11 relative); FLOAT ones to float.
double roundingOf(const DeepImage& image) {
    for (const Channel& c : image.channels())
        if (c.type == ChannelType::Half) return 1e-3;
    return 2e-7;
}

} // namespace

TEST_P(CollapseFile, ExactByDefault) {
    const DeepImage in = readDeepImage(deeptest::sharedData(GetParam()));
    CollapseStats stats;
    const DeepImage out = collapse(in, {}, &stats);
    EXPECT_LE(out.sampleCount(), in.sampleCount());
    EXPECT_LE(flattenDifference(in, out).max, roundingOf(in));
    EXPECT_EQ(deeptest::collapseStructureProblem(in, out), "");
    EXPECT_EQ(out.channels().size(), in.channels().size());
    EXPECT_EQ(out.hasMasks(), in.hasMasks());
}

TEST_P(CollapseFile, LimitWithTolerances) {
    const DeepImage in = readDeepImage(deeptest::sharedData(GetParam()));
    CollapseOptions o;
    o.depthTolerance = 0.01f;
    o.depthRelative = true;
    o.alphaTolerance = 0.01f;
    o.colorTolerance.reset();
    o.maxSamples = 2;
    CollapseStats stats;
    const DeepImage out = collapse(in, o, &stats);
    std::uint64_t over = 0;
    for (std::size_t p = 0; p < out.pixelCount(); ++p) over += out.sampleCount(p) > 2;
    EXPECT_EQ(over, stats.pixelsOverLimit);
    bool aboveLimit = false;
    for (std::size_t p = 0; p < in.pixelCount(); ++p)
        aboveLimit = aboveLimit || in.sampleCount(p) > 2;
    if (aboveLimit)
        EXPECT_LT(out.sampleCount(), in.sampleCount());
    else
        EXPECT_LE(out.sampleCount(), in.sampleCount());
    EXPECT_EQ(deeptest::collapseStructureProblem(in, out), "");
    // Exact clustering first, then the limit: the error is within the measured costs.
    o.depthTolerance = 0.0f;
    o.depthRelative = false;
    o.alphaTolerance = 0.0f;
    o.colorTolerance = 0.0f;
    const DeepImage limited = collapse(in, o, &stats);
    EXPECT_LE(flattenDifference(in, limited).max, stats.maxMergeCost + roundingOf(in));
}

INSTANTIATE_TEST_SUITE_P(SharedData, CollapseFile,
                         ::testing::Values("openexr/42.deep.exr", "exrflatten/sample2.exr",
                                           "oiio/testsuite_oiiotool-deep_src_deepalpha.exr",
                                           "opendcx/dcx_random.exr", "opendcx/dcx_matte.exr",
                                           "opendcx/dcx_volume_surface.exr",
                                           "openexr-images/LowResLeftView_Trunks.exr"),
                         [](const auto& info) {
                             std::string name = info.param;
                             for (char& c : name)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return name;
                         });
