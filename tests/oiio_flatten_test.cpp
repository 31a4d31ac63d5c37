// flatten() against OpenImageIO's ImageBufAlgo::flatten on tidy legacy files, where OpenImageIO's
// assumption of tidy input holds and both must agree to half-float precision.
#include "test_data.h"

#include <deep/deep_state.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

using namespace deep;

namespace {

bool hasVolumes(const DeepImage& image) {
    for (std::size_t i = 0; i < image.sampleCount(); ++i)
        if (image.zBack()[i] != image.zFront()[i]) return true;
    return false;
}

class OiioFlatten : public ::testing::TestWithParam<std::string> {};

TEST_P(OiioFlatten, AgreesToHalfPrecisionOnLegacyPointFiles) {
    const std::string path = GetParam();
    const DeepImage image = readDeepImage(path);
    ASSERT_FALSE(image.hasMasks());
    const StateReport state = measureState(image);
    // OpenImageIO's flatten is right only for tidy input: files whose point samples coincide
    // (sorted, not tidy) are first merged with OpenImageIO's own merge_overlaps.
    ASSERT_GE(int(state.state), int(DeepState::Sorted)) << path;
    ASSERT_TRUE(state.state == DeepState::Tidy || !hasVolumes(image)) << path;

    FlattenOptions o;
    o.depth = false;
    const FlatImage ours = flatten(image, o);

    OIIO::ImageBuf deepBuf(path);
    ASSERT_TRUE(deepBuf.read(0, 0, true, OIIO::TypeFloat)) << deepBuf.geterror();
    ASSERT_TRUE(deepBuf.deep());
    if (state.state != DeepState::Tidy) {
        OIIO::DeepData& dd = *deepBuf.deepdata();
        for (OIIO::imagesize_t p = 0; p < dd.pixels(); ++p) dd.merge_overlaps(int64_t(p));
    }
    OIIO::ImageBuf theirs = OIIO::ImageBufAlgo::flatten(deepBuf);
    ASSERT_FALSE(theirs.has_error()) << theirs.geterror();

    const OIIO::ImageSpec& spec = theirs.spec();
    ASSERT_EQ(spec.x, image.dataWindow().min.x);
    ASSERT_EQ(spec.y, image.dataWindow().min.y);
    int compared = 0;
    for (int c = 0; c < ours.channelCount(); ++c) {
        const int tc = spec.channelindex(ours.channelNames()[std::size_t(c)]);
        if (tc < 0) continue;
        ++compared;
        double maxDiff = 0.0;
        for (int y = 0; y < ours.height(); ++y)
            for (int x = 0; x < ours.width(); ++x) {
                const float a = ours.at(c, image.dataWindow().min.x + x, image.dataWindow().min.y + y);
                const float b = theirs.getchannel(spec.x + x, spec.y + y, 0, tc);
                // Half precision: 2^-11 relative, plus an absolute floor for tiny values.
                const double tol = 1e-3 * std::max(std::fabs(a), std::fabs(b)) + 2e-4;
                maxDiff = std::max(maxDiff, double(std::fabs(a - b)));
                ASSERT_NEAR(a, b, tol) << path << " channel " << ours.channelNames()[std::size_t(c)]
                                       << " pixel " << x << "," << y;
            }
        std::printf("[ oiio     ] %s %s max difference %.3g\n",
                    std::filesystem::path(path).filename().c_str(),
                    ours.channelNames()[std::size_t(c)].c_str(), maxDiff);
    }
    EXPECT_GE(compared, 1);
}

std::vector<std::string> tidyLegacyFiles() {
    return {deeptest::sharedData("openexr/11.deep.exr"),
            deeptest::sharedData("openexr/42.deep.exr"),
            deeptest::sharedData("openexr/64.deep.exr"),
            deeptest::sharedData("openexr-images/LowResLeftView_Balls.exr"),
            deeptest::sharedData("openexr-images/LowResLeftView_Leaves.exr"),
            deeptest::sharedData("openexr-images/LowResLeftView_Trunks.exr"),
            deeptest::sharedData("exrflatten/sample1.exr"),
            deeptest::sharedData("oiio/testsuite_iinfo_src_tinydeep.exr"),
            deeptest::sharedData("oiio/testsuite_oiiotool-deep_src_deepalpha.exr")};
}

INSTANTIATE_TEST_SUITE_P(SharedData, OiioFlatten, ::testing::ValuesIn(tidyLegacyFiles()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string n = std::filesystem::path(info.param).stem().string();
                             for (auto& ch : n)
                                 if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });

} // namespace
