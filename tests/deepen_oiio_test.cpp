// deepen() against OpenImageIO's ImageBufAlgo::deepen (what oiiotool --deepen runs) on flat
// images made by flattening shared deep files, and flatten(deepen(f)) == f. OpenImageIO 2.4.7
// keeps a pixel when any value other than Z is non-zero, or when Z is finite and non-zero; it
// fails with "deep images not supported" on an image without a Z channel (oiiotool too).
#include "test_data.h"

#include <deep/deepen.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

using namespace deep;

namespace {

OIIO::ImageBuf toImageBuf(const FlatImage& f) {
    OIIO::ImageSpec spec(f.width(), f.height(), f.channelCount(), OIIO::TypeFloat);
    spec.x = f.dataWindow().min.x;
    spec.y = f.dataWindow().min.y;
    spec.channelnames = f.channelNames();
    spec.alpha_channel = f.findChannel("A");
    spec.z_channel = f.findChannel("Z");
    OIIO::ImageBuf buf(spec);
    std::vector<float> px(std::size_t(f.channelCount()));
    for (int y = f.dataWindow().min.y; y <= f.dataWindow().max.y; ++y)
        for (int x = f.dataWindow().min.x; x <= f.dataWindow().max.x; ++x) {
            for (int c = 0; c < f.channelCount(); ++c) px[std::size_t(c)] = f.at(c, x, y);
            buf.setpixel(x, y, px.data(), int(px.size()));
        }
    return buf;
}

FlatImage withoutZ(const FlatImage& f) {
    std::vector<std::string> names;
    for (const std::string& n : f.channelNames())
        if (n != "Z") names.push_back(n);
    FlatImage out(f.dataWindow(), f.displayWindow(), names);
    for (int c = 0; c < out.channelCount(); ++c) {
        const int src = f.findChannel(names[std::size_t(c)]);
        std::copy(f.plane(src), f.plane(src) + f.pixelCount(), out.plane(c));
    }
    return out;
}

struct Comparison {
    std::size_t both = 0, oursOnly = 0, theirsOnly = 0, unexplained = 0;
};

// Pixel by pixel: sample counts, and where both have a sample, every value and the depth.
Comparison compare(const FlatImage& flat, const DeepImage& ours, const OIIO::ImageBuf& theirs,
                   float zvalue) {
    Comparison r;
    const OIIO::DeepData& dd = *theirs.deepdata();
    const OIIO::ImageSpec& spec = theirs.spec();
    const int zFlat = flat.findChannel("Z");
    for (int y = flat.dataWindow().min.y; y <= flat.dataWindow().max.y; ++y)
        for (int x = flat.dataWindow().min.x; x <= flat.dataWindow().max.x; ++x) {
            const std::int64_t p = std::int64_t(y - spec.y) * spec.width + (x - spec.x);
            const int n = dd.samples(p);
            const std::uint32_t m = ours.sampleCount(x, y);
            bool anyValue = false;
            for (int c = 0; c < flat.channelCount(); ++c)
                if (c != zFlat) anyValue = anyValue || flat.at(c, x, y) != 0.0f;
            const float z = zFlat >= 0 ? flat.at(zFlat, x, y) : zvalue;
            if (n == 1 && m == 1) {
                ++r.both;
                const std::size_t k = ours.samples(x, y).begin;
                EXPECT_EQ(ours.zFront()[k], dd.deep_value(p, spec.channelindex("Z"), 0))
                    << x << "," << y;
                for (int c = 0; c < ours.channelCount(); ++c) {
                    const int tc = spec.channelindex(ours.channels()[std::size_t(c)].name);
                    EXPECT_GE(tc, 0);
                    if (tc < 0) continue;
                    EXPECT_EQ(ours.channelData(c)[k], dd.deep_value(p, tc, 0)) << x << "," << y;
                }
            } else if (m == 1 && n == 0) {
                ++r.oursOnly;
                ++r.unexplained;
            } else if (n == 1 && m == 0) {
                // Dropped by us: nothing to show at a finite depth, or a NaN depth.
                ++r.theirsOnly;
                r.unexplained += !((!anyValue && std::isfinite(z) && z != 0.0f) || std::isnan(z));
            } else if (n != 0 || m != 0) {
                ++r.unexplained;
            }
        }
    return r;
}

class DeepenOiio : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(DeepenOiio, AgreesWithImageBufAlgoDeepen) {
    FlatImage flat = flatten(readDeepImage(deeptest::sharedData(GetParam())));
    ASSERT_GE(flat.findChannel("Z"), 0);
    // Plant the cases where the rules differ or could: an all-zero pixel at a finite depth
    // (OpenImageIO keeps it, we drop it), something at infinite depth (both keep it)
    // and colour at a NaN depth (OpenImageIO keeps a NaN sample, we drop it).
    const int z = flat.findChannel("Z");
    const Box2i& w = flat.dataWindow();
    auto plant = [&](int x, float zValue, float color, float alpha) {
        for (int c = 0; c < flat.channelCount(); ++c)
            flat.at(c, x, w.min.y) = c == z                                       ? zValue
                                     : flat.channelNames()[std::size_t(c)] == "A" ? alpha
                                                                                  : color;
    };
    const float inf = std::numeric_limits<float>::infinity(),
                nan = std::numeric_limits<float>::quiet_NaN();
    plant(w.min.x, 5.0f, 0.0f, 0.0f);
    plant(w.min.x + 1, inf, 0.25f, 0.5f);
    plant(w.min.x + 2, nan, 0.25f, 0.5f);

    const DeepImage ours = deepen(flat);
    const OIIO::ImageBuf theirs = OIIO::ImageBufAlgo::deepen(toImageBuf(flat));
    ASSERT_FALSE(theirs.has_error()) << theirs.geterror();
    ASSERT_TRUE(theirs.deep());
    const Comparison withZ = compare(flat, ours, theirs, 0.0f);
    std::printf("[ oiio     ] %s with Z: %zu pixels agree, %zu kept only by OpenImageIO\n",
                GetParam().c_str(), withZ.both, withZ.theirsOnly);
    EXPECT_EQ(withZ.unexplained, 0u);
    EXPECT_GE(withZ.theirsOnly, 2u);
    EXPECT_GT(withZ.both, 100u);
    EXPECT_EQ(ours.sampleCount(w.min.x + 1, w.min.y), 1u); // colour at infinite depth is kept

    // Without Z both use a constant depth and the same rule, were OpenImageIO to run.
    const FlatImage noZ = withoutZ(flat);
    DeepenOptions o;
    o.depth = 2.5f;
    const DeepImage oursNoZ = deepen(noZ, o);
    const OIIO::ImageBuf theirsNoZ = OIIO::ImageBufAlgo::deepen(toImageBuf(noZ), 2.5f);
    if (theirsNoZ.has_error()) {
        EXPECT_NE(theirsNoZ.geterror().find("deep images not supported"), std::string::npos)
            << theirsNoZ.geterror();
        std::printf("[ oiio     ] without Z OpenImageIO fails (deep images not supported)\n");
        return;
    }
    const Comparison plain = compare(noZ, oursNoZ, theirsNoZ, 2.5f);
    EXPECT_EQ(plain.oursOnly + plain.theirsOnly + plain.unexplained, 0u);
    EXPECT_EQ(plain.both, oursNoZ.sampleCount());
}

TEST_P(DeepenOiio, FlattenOfDeepenIsTheFlatImage) {
    const FlatImage flat = flatten(readDeepImage(deeptest::sharedData(GetParam())));
    const FlatImage back = flatten(deepen(flat));
    ASSERT_EQ(back.channelNames(), flat.channelNames());
    const int a = flat.findChannel("A"), z = flat.findChannel("Z");
    for (int c = 0; c < flat.channelCount(); ++c)
        for (std::size_t p = 0; p < flat.pixelCount(); ++p) {
            if (c == z && !(flat.plane(a)[p] > 0)) continue; // Z is +inf where nothing adds alpha
            ASSERT_EQ(back.plane(c)[p], flat.plane(c)[p])
                << flat.channelNames()[std::size_t(c)] << " " << p;
        }
}

INSTANTIATE_TEST_SUITE_P(SharedData, DeepenOiio,
                         ::testing::Values("openexr-images/LowResLeftView_Balls.exr",
                                           "exrflatten/sample1.exr",
                                           "oiio/testsuite_oiiotool-deep_src_deepalpha.exr",
                                           "opendcx/dcx_random.exr"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string n = info.param.substr(info.param.find('/') + 1);
                             n = n.substr(0, n.size() - 4);
                             for (auto& ch : n)
                                 if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });
