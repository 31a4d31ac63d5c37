// recolor() on shared files: recolouring with the image's own flatten changes nothing, and an
// alpha-only deep render (Arnold's deepalpha.exr) takes a beauty's colour so that its flatten is
// that beauty.
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/recolor.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace deep;

namespace {

FlatImage flat(const DeepImage& image) {
    FlattenOptions o;
    o.depth = false;
    return flatten(image, o);
}

class RecolorFile : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(RecolorFile, WithItsOwnFlattenNothingChanges) {
    const DeepImage deep = readDeepImage(deeptest::sharedData(GetParam()));
    const FlatImage own = flat(deep);
    for (bool target : {false, true}) {
        RecolorOptions byColor;
        byColor.distribution = RecolorDistribution::Color;
        byColor.targetAlpha = target;
        const DeepImage same = recolor(deep, own, byColor);
        double worst = 0;
        for (int c = 0; c < deep.channelCount(); ++c) {
            if (deep.channels()[std::size_t(c)].type == ChannelType::Uint) continue;
            for (std::size_t k = 0; k < deep.sampleCount(); ++k) {
                const double a = deep.channelData(c)[k], b = same.channelData(c)[k];
                worst = std::max(worst, std::fabs(a - b) / (1e-3 + std::fabs(a)));
            }
        }
        std::printf("[ recolor  ] %s colour%s: largest relative change of a sample value %.2g\n",
                    GetParam().c_str(), target ? " + target alpha" : "", worst);
        EXPECT_LT(worst, 1e-4);
        RecolorOptions byAlpha;
        byAlpha.targetAlpha = target;
        const FlatImage f = flat(recolor(deep, own, byAlpha));
        double flatWorst = 0;
        for (int c = 0; c < own.channelCount(); ++c)
            for (std::size_t p = 0; p < own.pixelCount(); ++p)
                flatWorst = std::max(flatWorst, double(std::fabs(f.plane(c)[p] - own.plane(c)[p])));
        std::printf("[ recolor  ] %s alpha%s: largest change of the flattened image %.2g\n",
                    GetParam().c_str(), target ? " + target alpha" : "", flatWorst);
        EXPECT_LT(flatWorst, 1e-5);
    }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RecolorFile,
                         ::testing::Values("openexr-images/LowResLeftView_Balls.exr",
                                           "exrflatten/sample1.exr", "opendcx/dcx_random.exr",
                                           "openexr/42.deep.exr"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string n = info.param.substr(info.param.find('/') + 1);
                             n = n.substr(0, n.size() - 4);
                             for (auto& ch : n)
                                 if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });

TEST(RecolorFiles, AnAlphaOnlyRenderTakesTheBeautysColor) {
    const DeepImage deep =
        readDeepImage(deeptest::sharedData("oiio/testsuite_oiiotool-deep_src_deepalpha.exr"));
    ASSERT_EQ(deep.findChannel("R"), -1);
    const FlatImage alpha = flat(deep);
    // A beauty whose colour varies over the frame, premultiplied by the deep render's alpha.
    FlatImage beauty(alpha.dataWindow(), alpha.displayWindow(), {"R", "G", "B", "A"});
    const int a = alpha.findChannel("A");
    for (int y = alpha.dataWindow().min.y; y <= alpha.dataWindow().max.y; ++y)
        for (int x = alpha.dataWindow().min.x; x <= alpha.dataWindow().max.x; ++x) {
            const float av = alpha.at(a, x, y);
            beauty.at(0, x, y) = av * float(x) / float(alpha.width());
            beauty.at(1, x, y) = av * float(y) / float(alpha.height());
            beauty.at(2, x, y) = av * 0.5f;
            beauty.at(3, x, y) = av;
        }
    RecolorStats stats;
    const DeepImage out = recolor(deep, beauty, {}, &stats);
    EXPECT_EQ(stats.lostPixels, 0u);
    ASSERT_GE(out.findChannel("R"), 0);
    const FlatImage f = flat(out);
    double worst = 0;
    for (const char* name : {"R", "G", "B", "A"})
        for (std::size_t p = 0; p < f.pixelCount(); ++p)
            worst = std::max(worst, double(std::fabs(f.plane(f.findChannel(name))[p] -
                                                     beauty.plane(beauty.findChannel(name))[p])));
    EXPECT_LT(worst, 1e-5);
}
