// transform() on the shared third-party files: integer and subpixel translations undone exactly,
// the flattened total kept by subpixel-exact translations, and the measured difference between
// flattening a transformed image and transforming the flattened image (docs/transform.md).
#include "compare.h"
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/transform.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

using namespace deep;

namespace {

class TransformFile : public ::testing::TestWithParam<deeptest::DeepPart> {};

DeepImage readPart(const deeptest::DeepPart& p) {
    ReadOptions o;
    o.part = p.part;
    return readDeepImage(p.file, o);
}

FlatImage flat(const DeepImage& image) {
    FlattenOptions o;
    o.depth = false;
    return flatten(image, o);
}

// The flat counterpart of transform(): each output pixel is the mean of the input pixel values
// (0 outside the data window) at the same 64 k^2 points that transform() uses with k points per
// subpixel side (k = 1: the subpixel centres, as the Nearest filter).
FlatImage transformFlat(const FlatImage& in, const Affine2D& m, int k) {
    const Affine2D inv = m.inverse();
    const Box2i w = transformedWindow(in.dataWindow(), m);
    FlatImage out(w, in.displayWindow(), in.channelNames());
    const Box2i& dw = in.dataWindow();
    const int n = 8 * k;
    std::vector<double> sum(std::size_t(in.channelCount()));
    for (int y = w.min.y; y <= w.max.y; ++y)
        for (int x = w.min.x; x <= w.max.x; ++x) {
            std::fill(sum.begin(), sum.end(), 0.0);
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    const double px = x + (i + 0.5) / n, py = y + (j + 0.5) / n;
                    const double u = std::floor(inv.a * px + inv.b * py + inv.c);
                    const double v = std::floor(inv.d * px + inv.e * py + inv.f);
                    if (u < dw.min.x || u > dw.max.x || v < dw.min.y || v > dw.max.y) continue;
                    const std::size_t p = in.pixelIndex(int(u), int(v));
                    for (int c = 0; c < in.channelCount(); ++c)
                        sum[std::size_t(c)] += in.plane(c)[p];
                }
            for (int c = 0; c < in.channelCount(); ++c)
                out.at(c, x, y) = float(sum[std::size_t(c)] / (n * n));
        }
    return out;
}

struct Difference {
    double max = 0, mean = 0, rms = 0;
    std::size_t pixels = 0, over1e3 = 0; // pixels compared, pixels differing by more than 1e-3
};

// Per pixel the largest |a - b| over R, G, B, A, over the union of the two windows (0 outside).
Difference difference(const FlatImage& a, const FlatImage& b) {
    Difference d;
    Box2i u = a.dataWindow();
    u.extendBy(b.dataWindow());
    for (int y = u.min.y; y <= u.max.y; ++y)
        for (int x = u.min.x; x <= u.max.x; ++x) {
            double worst = 0;
            for (const char* name : {"R", "G", "B", "A"}) {
                const int ca = a.findChannel(name), cb = b.findChannel(name);
                const bool ina = a.dataWindow().intersects(Imath::V2i(x, y)),
                           inb = b.dataWindow().intersects(Imath::V2i(x, y));
                const double va = ca >= 0 && ina ? a.at(ca, x, y) : 0.0,
                             vb = cb >= 0 && inb ? b.at(cb, x, y) : 0.0;
                worst = std::max(worst, std::fabs(va - vb));
            }
            d.max = std::max(d.max, worst);
            d.mean += worst;
            d.rms += worst * worst;
            d.over1e3 += worst > 1e-3;
            ++d.pixels;
        }
    d.mean /= double(d.pixels);
    d.rms = std::sqrt(d.rms / double(d.pixels));
    return d;
}

} // namespace

TEST_P(TransformFile, IntegerTranslationIsUndoneBitForBit) {
    const DeepImage image = readPart(GetParam());
    const DeepImage moved = transform(image, Affine2D::translate(7, -3));
    EXPECT_EQ(moved.sampleCount(), image.sampleCount());
    EXPECT_EQ(deeptest::bitDifference(transform(moved, Affine2D::translate(-7, 3)), image), "");
}

TEST_P(TransformFile, HalfPixelTranslationKeepsTheFlattenedTotal) {
    const DeepImage image = readPart(GetParam());
    if (image.sampleCount() == 0) GTEST_SKIP() << "no samples";
    bool values = false;
    for (const Channel& c : image.channels()) values = values || c.role != ChannelRole::Id;
    // (flatten of an image without colour or alpha, asked for no depth, has no channels at all)
    if (!values) GTEST_SKIP() << "no colour or alpha channel";
    const FlatImage before = flat(image),
                    after = flat(transform(image, Affine2D::translate(0.5, -0.5)));
    for (const std::string& name : before.channelNames()) {
        const int a = before.findChannel(name), b = after.findChannel(name);
        ASSERT_GE(b, 0) << name;
        double sa = 0, sb = 0, scale = 0;
        for (std::size_t p = 0; p < before.pixelCount(); ++p)
            sa += before.plane(a)[p], scale += std::fabs(before.plane(a)[p]);
        for (std::size_t p = 0; p < after.pixelCount(); ++p) sb += after.plane(b)[p];
        EXPECT_NEAR(sb, sa, 1e-5 * (1 + scale)) << name;
    }
}

INSTANTIATE_TEST_SUITE_P(SharedFiles, TransformFile, ::testing::ValuesIn(deeptest::goodDeepParts()),
                         [](const auto& info) { return deeptest::deepPartName(info.param); });

TEST(TransformFiles, SubpixelTranslationIsUndoneOnOpenDcxMasks) {
    // Masks stored as NaN and denormal patterns, split over neighbours and joined back. The file's
    // pixels are not depth-sorted and the pixels the fragments meet in are sorted, so each pixel is
    // compared as a set of samples (a split mask 0 comes back full).
    const DeepImage image = readDeepImage(deeptest::sharedData("opendcx/dcx_random.exr"));
    const DeepImage back = transform(transform(image, Affine2D::translate(0.625, 0.375)),
                                     Affine2D::translate(-0.625, -0.375));
    auto key = [](const DeepImage& im, std::size_t k) {
        std::vector<std::uint64_t> v{std::uint64_t(effectiveMask(im.masks()[k])), im.flags()[k]};
        for (const float* p : {im.zFront(), im.zBack()}) {
            std::uint32_t b;
            std::memcpy(&b, p + k, 4);
            v.push_back(b);
        }
        for (int c = 0; c < im.channelCount(); ++c) {
            std::uint32_t b;
            std::memcpy(&b, im.channelData(c) + k, 4);
            v.push_back(b);
        }
        return v;
    };
    std::size_t differing = 0;
    for (int y = image.dataWindow().min.y; y <= image.dataWindow().max.y; ++y)
        for (int x = image.dataWindow().min.x; x <= image.dataWindow().max.x; ++x) {
            const SampleRange a = image.samples(x, y), b = back.samples(x, y);
            ASSERT_EQ(a.count, b.count) << x << "," << y;
            std::vector<std::vector<std::uint64_t>> ka, kb;
            for (std::uint32_t k = 0; k < a.count; ++k)
                ka.push_back(key(image, a.begin + k)), kb.push_back(key(back, b.begin + k));
            std::sort(ka.begin(), ka.end());
            std::sort(kb.begin(), kb.end());
            differing += ka != kb;
        }
    EXPECT_EQ(differing, 0u);
    // And the result survives a write and read, masks bit for bit.
    const std::string path = deeptest::scratchDir("transform_dcx") + "/moved.exr";
    const DeepImage moved = transform(image, Affine2D::rotate(90, 8, 8));
    writeDeepImage(path, moved);
    EXPECT_EQ(deeptest::bitDifference(readDeepImage(path), moved), "");
}

// flatten(transform(image)) against transform(flatten(image)) for a fractional translation, with
// both filters; the figures are quoted in docs/transform.md.
TEST(TransformFiles, FlattenOfTransformAgainstTransformOfFlatten) {
    const Affine2D m = Affine2D::translate(10.3, -4.6);
    for (const char* file : {"openexr-images/LowResLeftView_Balls.exr", "exrflatten/sample1.exr",
                             "opendcx/dcx_random.exr"}) {
        const DeepImage image = readDeepImage(deeptest::sharedData(file));
        const FlatImage f = flat(image);
        for (TransformFilter filter : {TransformFilter::Nearest, TransformFilter::Box}) {
            TransformOptions o;
            o.filter = filter;
            const auto t0 = std::chrono::steady_clock::now();
            const DeepImage moved = transform(image, m, o);
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const FlatImage deepFirst = flat(moved);
            const int k = filter == TransformFilter::Box ? o.boxPoints : 1;
            const Difference same = difference(deepFirst, transformFlat(f, m, k));
            const Difference area = difference(deepFirst, transformFlat(f, m, 4));
            std::printf(
                "%s %s: samples %zu -> %zu (x%.2f), %.3f s; vs flat with the same points: max %.3g "
                "mean %.3g rms %.3g, >1e-3 in %zu of %zu pixels; vs flat area (4x4 a subpixel): "
                "max %.3g mean %.3g\n",
                file, toString(filter), image.sampleCount(), moved.sampleCount(),
                double(moved.sampleCount()) / double(image.sampleCount()), seconds, same.max,
                same.mean, same.rms, same.over1e3, same.pixels, area.max, area.mean);
            if (filter == TransformFilter::Nearest && !image.hasMasks()) {
                // Legacy samples cover whole pixels: per subpixel the two orders see the same
                // input pixel, so they agree to rounding.
                EXPECT_LT(same.max, 1e-5) << file;
            } else if (!image.hasMasks()) {
                EXPECT_LT(same.mean, 0.02) << file;
            }
        }
    }
}
