// flatten(): analytic cases from the paper, OpenEXR's rules and the exact overlap model.
#include "deep_builder.h"

#include <deep/flatten.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace deep;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

constexpr Flags kHard = kFlagHardSurface;

struct Rgba {
    double r, g, b, a;
};

Rgba flatPixel(const DeepImage& image, const FlattenOptions& o = {}, int x = 0, int y = 0) {
    const FlatImage f = flatten(image, o);
    return {f.at(f.findChannel("R"), x, y), f.at(f.findChannel("G"), x, y),
            f.at(f.findChannel("B"), x, y), f.at(f.findChannel("A"), x, y)};
}

FlattenOptions numeric(int steps) {
    FlattenOptions o;
    o.mode = FlattenMode::Numeric;
    o.steps = steps;
    return o;
}

FlattenOptions legacy() {
    FlattenOptions o;
    o.legacy = true;
    return o;
}

#define EXPECT_RGBA(p, R, G, B, A, tol)                                                        \
    do {                                                                                       \
        EXPECT_NEAR((p).r, R, tol);                                                            \
        EXPECT_NEAR((p).g, G, tol);                                                            \
        EXPECT_NEAR((p).b, B, tol);                                                            \
        EXPECT_NEAR((p).a, A, tol);                                                            \
    } while (0)

} // namespace

TEST(Flatten, EmptyPixelIsTransparentBlackWithInfiniteZ) {
    const FlatImage f = flatten(makeImage(2, 1, {{}, {}}));
    for (int c = 0; c < 4; ++c) EXPECT_EQ(f.at(c, 0, 0), 0.0f);
    EXPECT_TRUE(std::isinf(f.at(f.findChannel("Z"), 1, 0)));
}

TEST(Flatten, PaperCaseASameHalfRedInFront) {
    // Red and blue opaque hard surfaces on the same half, red in front: 0.5 red, alpha 0.5.
    const DeepImage img = makePixel({{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kHard},
                                     {2, 2, 0, 0, 1, 1, kMaskLeftHalf, kHard}});
    EXPECT_RGBA(flatPixel(img), 0.5, 0, 0, 0.5, 1e-7);
}

TEST(Flatten, PaperCaseBOppositeHalves) {
    const DeepImage img = makePixel({{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kHard},
                                     {2, 2, 0, 0, 1, 1, kMaskRightHalf, kHard}});
    EXPECT_RGBA(flatPixel(img), 0.5, 0, 0.5, 1.0, 1e-7);
}

TEST(Flatten, PaperCasesWithoutMasksAreIndistinguishable) {
    // Legacy: each surface is alpha 0.5 over the whole pixel; both cases give the same answer.
    const DeepImage a = makePixel({{1, 1, 0.5, 0, 0, 0.5}, {2, 2, 0, 0, 0.5, 0.5}});
    EXPECT_RGBA(flatPixel(a), 0.5, 0, 0.25, 0.75, 1e-7);
    const DeepImage withMasks = makePixel({{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kHard},
                                           {2, 2, 0, 0, 1, 1, kMaskRightHalf, kHard}});
    // The legacy flatten of the masked file ignores masks: opaque red over everything.
    EXPECT_RGBA(flatPixel(withMasks, legacy()), 1, 0, 0, 1, 1e-7);
}

TEST(Flatten, OpenExrMergeRuleForCoincidentSamples) {
    // Two coincident samples of alpha 0.5 give alpha 0.75, colour split by optical depth.
    const DeepImage img = makePixel({{1, 1, 0.5, 0, 0, 0.5}, {1, 1, 0, 0.5, 0, 0.5}});
    EXPECT_RGBA(flatPixel(img), 0.375, 0.375, 0, 0.75, 1e-7);
    // Coincident volumes over the same range behave the same.
    const DeepImage vol = makePixel({{1, 2, 0.5, 0, 0, 0.5}, {1, 2, 0, 0.5, 0, 0.5}});
    EXPECT_RGBA(flatPixel(vol), 0.375, 0.375, 0, 0.75, 1e-7);
}

TEST(Flatten, LogVolumeSplitByAnOpaqueSurfaceInside) {
    // Volume alpha 0.5 over [0, 2] with an opaque point at 1: the front half has alpha
    // 1 - sqrt(0.5) = 0.29289..., OpenEXR's split vector.
    const double front = 1.0 - std::sqrt(0.5);
    const DeepImage img = makePixel({{0, 2, 0.5, 0, 0, 0.5}, {1, 1, 0, 1, 0, 1}});
    EXPECT_RGBA(flatPixel(img), front, 1 - front, 0, 1.0, 1e-7);
}

TEST(Flatten, FogWithAnOpaqueSurfaceInside) {
    // Fog alpha 0.9 over [0, 10], green opaque surface at 2.5: a quarter of the fog in front.
    const double a = 0.9, fogFront = 1 - std::pow(1 - a, 0.25);
    const DeepImage img = makePixel({{0, 10, 0.9f * 0.2f, 0.9f * 0.2f, 0.9f * 0.2f, 0.9f},
                                     {2.5, 2.5, 0, 1, 0, 1, 0, kHard}});
    const Rgba p = flatPixel(img);
    const double fogColor = 0.2 * fogFront; // colour per alpha 0.2
    EXPECT_NEAR(p.r, fogColor, 1e-6);
    EXPECT_NEAR(p.g, fogColor + (1 - fogFront), 1e-6);
    EXPECT_NEAR(p.a, 1.0, 1e-7);
}

TEST(Flatten, MatteHoldsOutWithoutLeakingColor) {
    // A matte of alpha 0.5 (with colour, as OpenDCX's test file) in front of opaque red.
    const DeepImage img = makePixel({{1, 2, 0.3f, 0, 0, 0.5, kMaskFull, kFlagMatte | kHard},
                                     {3, 3, 1, 0, 0, 1, kMaskFull, kHard}});
    EXPECT_RGBA(flatPixel(img), 0.5, 0, 0, 0.5, 1e-7);
    // An opaque coloured matte over green leaves nothing (OpenDCX leaks the matte's 0.25).
    const DeepImage opaque = makePixel({{1, 1, 0.25, 0.25, 0.25, 1, 0, kFlagMatte},
                                        {2, 2, 0, 1, 0, 1}});
    EXPECT_RGBA(flatPixel(opaque), 0, 0, 0, 0, 0);
    // A thin matte inside a volume (OpenDCX leaks here too).
    const DeepImage thin = makePixel({{1, 3, 0.25, 0.25, 0.25, 0.5}, {2, 2, 0.3f, 0, 0, 0.5, 0, kFlagMatte}});
    const double front = 1 - std::sqrt(0.5);
    const double behind = (1 - front) * 0.5 * front; // back half of the volume seen through the matte
    const Rgba p = flatPixel(thin);
    EXPECT_NEAR(p.a, front + behind, 1e-7);
    EXPECT_NEAR(p.r, 0.5 * (front + behind), 1e-7);
    EXPECT_NEAR(p.r, p.g, 1e-7);
}

TEST(Flatten, MatteOnHalfThePixelCutsHalf) {
    const DeepImage img = makePixel({{1, 1, 0, 0, 0, 1, kMaskLeftHalf, kFlagMatte | kHard},
                                     {2, 2, 1, 0, 0, 1, kMaskFull, kHard}});
    EXPECT_RGBA(flatPixel(img), 0.5, 0, 0, 0.5, 1e-7);
}

TEST(Flatten, IntersectingHardSurfacesBlendLinearly) {
    // Red [1,3] and green [2,4], both opaque hard surfaces. Over [1,2] red alone reaches
    // A = 0.5; over [2,3] the transmittance is 0.5 (1 - t)(1 - t/2): red adds
    // 0.5 * integral (1 - t/2) = 0.375, green 0.5 * 0.5 * integral (1 - t) = 0.125.
    const DeepImage img = makePixel({{1, 3, 1, 0, 0, 1, 0, kHard}, {2, 4, 0, 1, 0, 1, 0, kHard}});
    EXPECT_RGBA(flatPixel(img), 0.875, 0.125, 0, 1.0, 1e-7);
    // Numeric slicing converges to it.
    const Rgba n4 = flatPixel(img, numeric(4)), n256 = flatPixel(img, numeric(256));
    EXPECT_GT(std::fabs(n4.r - 0.875), std::fabs(n256.r - 0.875));
    EXPECT_NEAR(n256.r, 0.875, 1e-3);
}

TEST(Flatten, NumericConvergesToAnalyticOnMixedOverlaps) {
    const DeepImage img = makePixel({{0, 4, 0.2f, 0.1f, 0, 0.6f},
                                     {1, 3, 0, 0.5f, 0, 0.7f, 0, kHard},
                                     {2, 2, 0, 0, 0.3f, 0.4f},
                                     {2.5, 6, 0.1f, 0.1f, 0.1f, 0.9f, 0, kHard},
                                     {3, 5, 0.3f, 0, 0.3f, 0.5f}});
    const Rgba exact = flatPixel(img);
    double previous = 1.0;
    for (int steps : {1, 4, 16, 64, 256}) {
        const Rgba n = flatPixel(img, numeric(steps));
        const double err = std::fabs(n.r - exact.r) + std::fabs(n.g - exact.g) +
                           std::fabs(n.b - exact.b) + std::fabs(n.a - exact.a);
        EXPECT_LE(err, previous + 1e-9) << steps;
        previous = err;
    }
    EXPECT_LT(previous, 1e-4);
}

TEST(Flatten, OverlappingVolumesAreNotOrderDependent) {
    // OpenImageIO assumes tidy input and gets overlapping volumes wrong; the exact model is
    // symmetric in the two volumes.
    const DeepImage ab = makePixel({{0, 2, 0.5, 0, 0, 0.5}, {1, 3, 0, 0.5, 0, 0.5}});
    const DeepImage ba = makePixel({{1, 3, 0, 0.5, 0, 0.5}, {0, 2, 0.5, 0, 0, 0.5}});
    const Rgba p = flatPixel(ab), q = flatPixel(ba);
    EXPECT_RGBA(p, q.r, q.g, q.b, q.a, 0);
    EXPECT_NEAR(p.a, 0.75, 1e-7); // two independent 0.5 absorbers
}

TEST(Flatten, SixtyFourSubpixelsEachWithItsOwnSample) {
    std::vector<S> samples;
    for (int b = 0; b < 64; ++b)
        samples.push_back({float(b + 1), float(b + 1), b % 2 ? 1.0f : 0.0f, 0, b % 2 ? 0.0f : 1.0f, 1,
                           Mask(1) << b, kHard});
    EXPECT_RGBA(flatPixel(makePixel(samples)), 0.5, 0, 0.5, 1.0, 1e-7);
}

TEST(Flatten, ZIsTheNearestVisibleContributor) {
    const DeepImage img = makePixel({{1, 1, 0, 0, 0, 0},           // adds no alpha
                                     {2, 2, 0, 0, 0, 1, 0, kFlagMatte}, // matte: emits nothing
                                     {3, 3, 1, 0, 0, 1}});          // hidden behind the matte
    const FlatImage f = flatten(img);
    EXPECT_TRUE(std::isinf(f.at(f.findChannel("Z"), 0, 0)));
    const DeepImage visible = makePixel({{1, 1, 0, 0, 0, 0}, {2, 2, 0, 0, 0, 0.5}, {3, 3, 1, 0, 0, 1}});
    const FlatImage g = flatten(visible);
    EXPECT_EQ(g.at(g.findChannel("Z"), 0, 0), 2.0f);
}

TEST(Flatten, AlphaExtremesStayExactAndFinite) {
    // Alpha exactly 1 log volume: opaque from its front; exactly 0: pure emission.
    EXPECT_RGBA(flatPixel(makePixel({{1, 2, 0.5, 0, 0, 1}, {1.5, 1.5, 0, 1, 0, 1}})), 0.5, 0, 0, 1, 0);
    EXPECT_RGBA(flatPixel(makePixel({{1, 2, 0.25, 0, 0, 0}, {1.5, 1.5, 0, 1, 0, 1}})), 0.125, 1, 0, 1, 1e-7);
    for (float a : {1e-30f, 1e-7f, 1.0f - 1e-7f, 0.0f, 1.0f}) {
        const DeepImage img = makePixel({{0, 1e-7f, a * 0.5f, 0, 0, a},
                                         {1e-8f, 1e-6f, 0, a * 0.5f, 0, a, 0, kHard},
                                         {1e-6f, 1e30f, 0, 0, a, a}});
        const Rgba p = flatPixel(img);
        for (double v : {p.r, p.g, p.b, p.a}) EXPECT_TRUE(std::isfinite(v)) << a;
        EXPECT_GE(p.a, 0.0);
        EXPECT_LE(p.a, 1.0);
        const Rgba n = flatPixel(img, numeric(512));
        EXPECT_NEAR(n.a, p.a, 1e-4) << a;
    }
}

TEST(Flatten, TenThousandSamplesInOnePixel) {
    std::vector<S> samples;
    for (int i = 0; i < 10000; ++i)
        samples.push_back({float(i) * 0.01f, float(i) * 0.01f + 0.5f, 0.001f, 0, 0, 0.002f, 0,
                           i % 3 == 0 ? kHard : 0});
    const Rgba p = flatPixel(makePixel(samples));
    EXPECT_TRUE(std::isfinite(p.r));
    // 10,000 absorbers of 0.002 each: 1 - 0.998^10000 = 1 - 2e-9.
    EXPECT_NEAR(p.a, 1.0 - std::pow(0.998, 10000), 1e-6);
    EXPECT_NEAR(p.r, 0.5 * p.a, 1e-6); // colour per alpha 0.5 everywhere
}

TEST(Flatten, NonFiniteInputIsSanitisedAndCounted) {
    const float nan = std::nanf(""), inf = INFINITY;
    const DeepImage img = makePixel({{1, 1, nan, 0, 0, 0.5}, {2, 2, 0, inf, 0, 2.0f}, {nan, 3, 1, 1, 1, 1},
                                     {4, 4, 0, 0, 1, 1}});
    FlattenStats stats;
    const FlatImage f = flatten(img, {}, &stats);
    EXPECT_EQ(stats.nonFiniteValues, 2u);
    EXPECT_EQ(stats.alphaClamped, 1u);
    EXPECT_EQ(stats.badDepths, 1u);
    for (int c = 0; c < f.channelCount(); ++c) EXPECT_TRUE(std::isfinite(f.at(c, 0, 0)) || c == f.findChannel("Z"));
    EXPECT_NEAR(f.at(f.findChannel("A"), 0, 0), 1.0, 1e-7); // 0.5 then clamped 1
    EXPECT_NEAR(f.at(f.findChannel("B"), 0, 0), 0.0, 1e-7); // hidden behind the clamped sample
}

TEST(Flatten, AdditiveFragmentsSum) {
    // Two halves of one surface, resampled onto the same subpixels with weight 1/2 each.
    const Flags half = withPartialCount(kFlagAdditive | kHard, 128);
    const DeepImage img = makePixel({{1, 1, 1, 0, 0, 1, 0, half}, {1, 1, 1, 0, 0, 1, 0, half},
                                     {2, 2, 0, 0, 1, 1, 0, kHard}});
    EXPECT_RGBA(flatPixel(img), 1, 0, 0, 1, 1e-7);
    // Alone, a half-weight fragment is half the surface.
    const DeepImage one = makePixel({{1, 1, 1, 0, 0, 1, 0, half}, {2, 2, 0, 0, 1, 1, 0, kHard}});
    EXPECT_RGBA(flatPixel(one), 0.5, 0, 0.5, 1, 1e-7);
}

TEST(Flatten, ThreadCountDoesNotChangeBits) {
    std::vector<std::vector<S>> pixels;
    for (int p = 0; p < 64 * 16; ++p) {
        std::vector<S> s;
        for (int i = 0; i < p % 7; ++i)
            s.push_back({float((p * 7 + i * 3) % 11), float((p * 7 + i * 3) % 11 + i % 3), 0.1f * i, 0.05f, 0,
                         0.2f + 0.1f * i, Mask(0x9E3779B97F4A7C15ULL * (p + i)), Flags(i % 4)});
        pixels.push_back(s);
    }
    const DeepImage img = makeImage(64, 16, pixels);
    for (PixelFilter filter : {PixelFilter::Box, PixelFilter::Gaussian}) {
        FlattenOptions one, many;
        one.threads = 1;
        many.threads = 8;
        one.filter = many.filter = filter;
        const FlatImage a = flatten(img, one), b = flatten(img, many);
        for (int c = 0; c < a.channelCount(); ++c)
            for (std::size_t i = 0; i < a.pixelCount(); ++i)
                ASSERT_EQ(std::memcmp(&a.plane(c)[i], &b.plane(c)[i], 4), 0);
    }
}

TEST(Flatten, WideFiltersPreserveAConstantImage) {
    std::vector<std::vector<S>> pixels(9 * 9, {{1, 1, 0.25, 0.5, 0.75, 1, kMaskLeftHalf, kHard},
                                               {1, 1, 0.25, 0.5, 0.75, 1, kMaskRightHalf, kHard}});
    const DeepImage img = makeImage(9, 9, pixels);
    for (PixelFilter filter : {PixelFilter::Gaussian, PixelFilter::BlackmanHarris, PixelFilter::Mitchell}) {
        FlattenOptions o;
        o.filter = filter;
        const Rgba p = flatPixel(img, o, 4, 4);
        SCOPED_TRACE(int(filter));
        EXPECT_RGBA(p, 0.25, 0.5, 0.75, 1.0, 1e-6);
    }
}

TEST(Flatten, WideFilterSeesSubpixelsAtTheirPositions) {
    // Opaque white only on the left half of the middle pixel of a 3x1 strip. A symmetric filter
    // centred on the left pixel gets more of it than one centred on the right pixel.
    std::vector<std::vector<S>> pixels = {{}, {{1, 1, 1, 1, 1, 1, kMaskLeftHalf, kHard}}, {}};
    FlattenOptions o;
    o.filter = PixelFilter::Gaussian;
    const DeepImage img = makeImage(3, 1, pixels);
    const Rgba left = flatPixel(img, o, 0, 0), right = flatPixel(img, o, 2, 0);
    EXPECT_GT(left.a, right.a + 0.01);
    // Box flatten of the middle pixel: exactly half.
    EXPECT_NEAR(flatPixel(img, {}, 1, 0).a, 0.5, 1e-7);
}
