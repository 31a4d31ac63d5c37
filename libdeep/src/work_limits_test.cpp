// The per-pixel work limits: a pixel of many mutually overlapping samples is refused with an
// error naming it, by tidy, merge --tidy, holdout, flatten, collapse (and TileAccumulator),
// recolor and defocus; under the limit the result is the same as without one.
#include "compare.h"
#include "deep_builder.h"

#include <deep/collapse.h>
#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/flags.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/recolor.h>
#include <deep/sample_accumulator.h>
#include <deep/tidy.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <random>

using namespace deep;
using deeptest::S;

namespace {

// Pixel (1, 0) of a 2x1 image holds n volumes that all overlap, [i, i + n] (pieces ~ 2n^2);
// pixel (0, 0) one sample.
DeepImage overlappingVolumes(int n) {
    std::vector<S> v;
    for (int i = 0; i < n; ++i) v.push_back({float(i), float(i + n), 0.01f, 0.01f, 0.01f, 0.02f});
    return deeptest::makeImage(2, 1, {{{1, 1, 0.5f, 0, 0, 0.5f}}, v});
}

// n hard-surface volumes with random masks, all overlapping (the N^3 case of flatten).
DeepImage overlappingMaskedSurfaces(int n) {
    std::mt19937_64 rng(7);
    std::vector<S> v;
    for (int i = 0; i < n; ++i)
        v.push_back(
            {float(i), float(i + n), 0.01f, 0.02f, 0.03f, 0.05f, rng() | 1, kFlagHardSurface});
    return deeptest::makeImage(2, 1, {{}, v});
}

// n log volumes with random masks that all overlap, at distinct depths (the slow case of the
// sample limit K: every candidate merge is measured with the kernel in ~32 subpixels).
DeepImage overlappingMaskedVolumes(int n) {
    std::mt19937_64 rng(11);
    std::vector<S> v;
    for (int i = 0; i < n; ++i)
        v.push_back({float(i) / 1000.0f, float(i) / 1000.0f + 10.0f, 0.01f, 0.02f, 0.03f, 0.05f,
                     rng() | 1, kFlagsNone});
    return deeptest::makeImage(2, 1, {{{1, 1, 0.5f, 0, 0, 0.5f}}, v});
}

double secondsOf(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string thrownBy(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(WorkLimits, TidyRefusesAPixelOverItsPieceLimitAndNamesIt) {
    const DeepImage img = overlappingVolumes(40); // ~3,200 pieces
    WorkLimits small;
    small.maxPiecesPerPixel = 1000;
    const std::string e = thrownBy([&] { tidy(img, {1, small, {}}, nullptr); });
    EXPECT_NE(e.find("pixel (1, 0)"), std::string::npos) << e;
    EXPECT_NE(e.find("40 samples overlap"), std::string::npos) << e;
    EXPECT_NE(e.find("maxPiecesPerPixel"), std::string::npos) << e;
    // Under the limit, and unlimited: the same bits.
    WorkLimits none;
    none.maxPiecesPerPixel = 0;
    TidyStats stats;
    const DeepImage a = tidy(img, {1, {}, {}}, &stats), b = tidy(img, {1, none, {}}, nullptr);
    EXPECT_GT(stats.splits, 1500u); // coincident pieces then merge: 80 samples
    EXPECT_EQ(a.sampleCount(), 80u);
    EXPECT_EQ(deeptest::bitDifference(a, b), "");
}

TEST(WorkLimits, MergeTidyPassesItsLimits) {
    const DeepImage img = overlappingVolumes(40);
    MergeOptions o;
    o.tidy = true;
    o.limits.maxPiecesPerPixel = 1000;
    EXPECT_NE(thrownBy([&] { merge({&img}, o); }).find("pixel (1, 0)"), std::string::npos);
    o.limits.maxPiecesPerPixel = 4000;
    EXPECT_EQ(thrownBy([&] { merge({&img}, o); }), "");
}

TEST(WorkLimits, DefaultLimitsRefuseThousandsOfOverlappingVolumes) {
    // 3,000 volumes overlapping each other: 18 million pieces, over the default 2^22.
    const std::string e = thrownBy([&] { tidy(overlappingVolumes(3000), {1, {}, {}}); });
    EXPECT_NE(e.find("pixel (1, 0)"), std::string::npos) << e;
    EXPECT_NE(e.find(std::to_string(WorkLimits{}.maxPiecesPerPixel)), std::string::npos) << e;
}

TEST(WorkLimits, FlattenRefusesAPixelOverItsStepLimit) {
    const DeepImage img = overlappingMaskedSurfaces(30);
    FlattenOptions o;
    o.threads = 1;
    o.limits.maxStepsPerPixel = 10000;
    const std::string e = thrownBy([&] { flatten(img, o); });
    EXPECT_NE(e.find("pixel (1, 0)"), std::string::npos) << e;
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
    // The default limit lets it through, with the same values as no limit.
    FlattenOptions d, none;
    d.threads = none.threads = 1;
    none.limits.maxStepsPerPixel = 0;
    const FlatImage a = flatten(img, d), b = flatten(img, none);
    EXPECT_GT(a.plane(3)[1], 0.5f);
    EXPECT_EQ(a.plane(3)[1], b.plane(3)[1]);
    EXPECT_EQ(a.plane(0)[1], b.plane(0)[1]);
    // Numeric mode counts its slices: 64 slices an interval need 64 times the steps.
    FlattenOptions numeric;
    numeric.mode = FlattenMode::Numeric;
    numeric.steps = 64;
    numeric.limits.maxStepsPerPixel = 64 * 10000;
    EXPECT_NE(thrownBy([&] { flatten(img, numeric); }).find("pixel (1, 0)"), std::string::npos);
}

TEST(WorkLimits, DefaultLimitsAcceptHundredsOfOverlappingMaskedSurfaces) {
    // 300 masked hard surfaces overlapping (~150 a subpixel): once ~64 * 600 * 150^2 steps, over
    // the default 2^26, and refused; with the far surfaces' ramps as one running product
    // (FarRamps) an interval costs O(1 + near surfaces), and the pixel is let through.
    FlattenOptions o, none;
    o.threads = none.threads = 1;
    none.limits.maxStepsPerPixel = 0;
    const DeepImage img = overlappingMaskedSurfaces(300);
    const FlatImage a = flatten(img, o), b = flatten(img, none);
    EXPECT_EQ(a.plane(3)[1], b.plane(3)[1]);
    // Every surface is passed whole ([i, i + 300]): a subpixel of k of them lets 0.95^k through,
    // and colour / alpha is 0.2 in R for every one.
    std::mt19937_64 rng(7);
    std::vector<std::uint64_t> masks;
    for (int i = 0; i < 300; ++i) masks.push_back(rng() | 1);
    double alpha = 0.0;
    for (int bit = 0; bit < 64; ++bit) {
        int k = 0;
        for (std::uint64_t m : masks) k += (m >> bit) & 1;
        alpha += (1.0 - std::pow(0.95, k)) / 64.0;
    }
    EXPECT_NEAR(a.plane(3)[1], alpha, 1e-6);
    EXPECT_NEAR(a.plane(0)[1], 0.2 * alpha, 1e-6);
}

TEST(WorkLimits, DefaultLimitsAcceptTwentyThousandOverlappingVolumes) {
    // 20,000 volumes that all overlap, with random masks (64 subpixels of ~10,000 each): the
    // sweep costs O(n) steps a subpixel, far inside the default limit.
    std::mt19937_64 rng(7);
    std::vector<S> v;
    const float a = 1e-5f;
    for (int i = 0; i < 20000; ++i)
        v.push_back({float(i) / 1000.0f, float(i) / 1000.0f + 1000.0f, 0.5f * a, 0, 0, a, rng() | 1,
                     kFlagsNone});
    const DeepImage img = deeptest::makeImage(1, 1, {v});
    FlattenOptions o;
    o.threads = 1;
    const FlatImage f = flatten(img, o);
    // Whatever the overlap, a subpixel lets prod (1 - a) through; the pixel averages them.
    double alpha = 0.0;
    for (int bit = 0; bit < 64; ++bit) {
        int n = 0;
        for (const S& s : v) n += (s.mask >> bit) & 1;
        alpha += (1.0 - std::pow(1.0 - double(a), n)) / 64.0;
    }
    EXPECT_GT(alpha, 0.09);
    EXPECT_NEAR(f.plane(3)[0], alpha, 1e-6);
    EXPECT_NEAR(f.plane(0)[0], 0.5 * alpha, 1e-6); // colour / alpha is 0.5 everywhere
}

TEST(WorkLimits, HoldoutRefusesAPixelOverEitherLimit) {
    const DeepImage src = overlappingMaskedSurfaces(30);
    const DeepImage mask =
        deeptest::makeImage(2, 1, {{}, {{5, 40, 0, 0, 0, 0.5f, 0x00000000FFFFFFFFull}}});
    HoldoutOptions o;
    o.threads = 1;
    o.limits.maxPiecesPerPixel = 500;
    std::string e = thrownBy([&] { holdout(src, mask, o); });
    EXPECT_NE(e.find("holdout: pixel (1, 0): 31 samples overlap"), std::string::npos) << e;
    EXPECT_NE(e.find("maxPiecesPerPixel"), std::string::npos) << e;
    o.limits.maxPiecesPerPixel = 0;
    o.limits.maxStepsPerPixel = 10000;
    e = thrownBy([&] { holdout(src, mask, o); });
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
    // Default limits: done, and the same bits as without limits.
    HoldoutOptions d, none;
    d.threads = none.threads = 1;
    none.limits.maxPiecesPerPixel = none.limits.maxStepsPerPixel = 0;
    EXPECT_EQ(deeptest::bitDifference(holdout(src, mask, d), holdout(src, mask, none)), "");
}

TEST(WorkLimits, CollapseRefusesAPixelOverItsStepLimitQuickly) {
    const DeepImage img = overlappingMaskedVolumes(200);
    CollapseOptions o;
    o.threads = 1;
    o.maxSamples = 4;
    o.volumeBins = false; // the search alone (the bins' limit: volume_bins_test.cpp)
    o.limits.maxStepsPerPixel = 200000;
    std::string e;
    const double seconds = secondsOf([&] { e = thrownBy([&] { collapse(img, o); }); });
    EXPECT_NE(e.find("collapse: pixel (1, 0): 200 samples overlap and need more than 200000"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_LT(seconds, 1.0); // ~200,000 steps: milliseconds
}

TEST(WorkLimits, CollapseRefusesAPixelOverItsPieceLimit) {
    // 200 random masks cover ~32 subpixels each: ~6,400 pieces.
    CollapseOptions o;
    o.limits.maxPiecesPerPixel = 1000;
    const std::string e = thrownBy([&] { collapse(overlappingMaskedVolumes(200), o); });
    EXPECT_NE(e.find("collapse: pixel (1, 0): 200 samples overlap"), std::string::npos) << e;
    EXPECT_NE(e.find("maxPiecesPerPixel"), std::string::npos) << e;
    o.limits.maxPiecesPerPixel = 64 * 200;
    EXPECT_EQ(thrownBy([&] { collapse(overlappingMaskedVolumes(200), o); }), "");
}

TEST(WorkLimits, CollapseUnderTheLimitsGivesTheBitsOfNoLimit) {
    const DeepImage img = overlappingMaskedVolumes(60);
    WorkLimits none;
    none.maxPiecesPerPixel = none.maxStepsPerPixel = 0;
    for (CollapseOptions o : {CollapseOptions::exact(), CollapseOptions::recommended()}) {
        for (int k : {0, 4}) {
            o.maxSamples = k ? k : o.maxSamples;
            CollapseOptions u = o;
            u.limits = none;
            CollapseStats stats;
            const DeepImage a = collapse(img, o, &stats), b = collapse(img, u);
            if (k) EXPECT_GT(stats.limitMerges, 40u);
            EXPECT_EQ(deeptest::bitDifference(a, b), "") << k;
        }
    }
}

TEST(WorkLimits, TileAccumulatorRefusesAPixelOverItsStepLimitAndNamesIt) {
    CollapseOptions o;
    o.maxSamples = 4;
    o.volumeBins = false; // the search alone (the bins' limit: volume_bins_test.cpp)
    o.limits.maxStepsPerPixel = 100000;
    TileAccumulator acc(Box2i({10, 20}, {11, 21}), 3, o);
    std::mt19937_64 rng(3);
    const float rgb[3] = {0.01f, 0.02f, 0.03f};
    for (int i = 0; i < 200; ++i) {
        Hit h;
        h.mask = rng() | 1;
        h.zFront = float(i) / 1000.0f;
        h.zBack = h.zFront + 10.0f;
        h.alpha = 0.05f;
        h.values = rgb;
        h.flags = kFlagsNone;
        acc.addHit(11, 21, h);
    }
    CollapsedTile tile;
    const std::string e = thrownBy([&] { acc.collapse(tile); });
    EXPECT_NE(e.find("collapse: pixel (11, 21): 200 samples overlap"), std::string::npos) << e;
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
}

TEST(WorkLimits, RecolorRefusesAPixelOverEitherLimit) {
    const DeepImage deepImg = overlappingMaskedSurfaces(30);
    FlatImage beauty(deepImg.dataWindow(), deepImg.dataWindow(), {"R", "G", "B", "A"});
    for (int c = 0; c < 4; ++c) beauty.at(c, 1, 0) = 0.2f * float(c + 1);
    RecolorOptions o;
    o.threads = 1;
    o.targetAlpha = true;
    o.limits.maxStepsPerPixel = 20000;
    std::string e;
    const double seconds = secondsOf([&] { e = thrownBy([&] { recolor(deepImg, beauty, o); }); });
    EXPECT_NE(e.find("recolor: pixel (1, 0): 30 samples overlap and need more than 20000"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
    EXPECT_LT(seconds, 1.0);
    o.limits.maxStepsPerPixel = 0;
    o.limits.maxPiecesPerPixel = 100; // 30 samples times their subpixel groups
    e = thrownBy([&] { recolor(deepImg, beauty, o); });
    EXPECT_NE(e.find("recolor: pixel (1, 0): 30 samples overlap"), std::string::npos) << e;
    EXPECT_NE(e.find("maxPiecesPerPixel"), std::string::npos) << e;
    // Default limits: done, with the bits of no limit.
    RecolorOptions d = o, none = o;
    d.limits = {};
    none.limits.maxPiecesPerPixel = none.limits.maxStepsPerPixel = 0;
    EXPECT_EQ(deeptest::bitDifference(recolor(deepImg, beauty, d), recolor(deepImg, beauty, none)),
              "");
}

namespace {

// A one-pixel image of n thick volume samples that all overlap, each from depth 0.5 to 50 (a
// little deeper each), seen through wideOpenLens: every sample is cut into 44 slices of blur
// (CoC from 20.4 px in front to 1.6 px behind), and with the border pixel repeated the output
// pixel gathers the slices of up to 41 x 41 copies of it.
DeepImage overlappingThickFog(int n) {
    std::vector<S> v;
    for (int i = 0; i < n; ++i)
        v.push_back(
            {0.5f + float(i) * 1e-4f, 50.0f + float(i) * 1e-4f, 0.001f, 0.001f, 0.001f, 0.002f});
    return deeptest::makeImage(1, 1, {v});
}

DefocusCamera wideOpenLens() {
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.fStop = 1;
    c.focusDistance = 6;
    c.imageWidthPx = 320; // A P = 0.025 m x 444 px
    return c;
}

} // namespace

TEST(WorkLimits, DefocusRefusesAPixelOverEitherLimitQuickly) {
    const DeepImage img = overlappingThickFog(2000);
    DefocusOptions o;
    o.threads = 1;
    o.volumeSliceRatio = 0; // steps of 0.5 px: 44 slices a sample
    // Default limits: 88,000 slices pass the piece limit; the pieces the output pixel gathers
    // pass 2^26 / 64 and it is refused within a second or so, not after minutes.
    std::string e;
    const double seconds =
        secondsOf([&] { e = thrownBy([&] { defocus(img, wideOpenLens(), o); }); });
    EXPECT_NE(e.find("defocus: pixel (0, 0): "), std::string::npos) << e;
    EXPECT_NE(e.find(std::to_string(WorkLimits{}.maxStepsPerPixel) + " compositing steps"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_LT(seconds, 10.0);
    // The piece limit is met while cutting, before any scatter.
    o.limits.maxPiecesPerPixel = 50000;
    e = thrownBy([&] { defocus(img, wideOpenLens(), o); });
    EXPECT_NE(e.find("defocus: pixel (0, 0): 2000 samples overlap and would be cut into more than "
                     "50000 pieces"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("maxPiecesPerPixel"), std::string::npos) << e;
}

TEST(WorkLimits, DefocusUnderItsLimitsIsTheSameAsWithout) {
    const DeepImage img = overlappingThickFog(20);
    DefocusOptions d, none;
    d.threads = none.threads = 1;
    d.volumeSliceRatio = none.volumeSliceRatio = 0; // steps of 0.5 px: 44 slices a sample
    none.limits.maxPiecesPerPixel = none.limits.maxStepsPerPixel = 0;
    const DeepImage a = defocus(img, wideOpenLens(), d), b = defocus(img, wideOpenLens(), none);
    EXPECT_GE(a.sampleCount(), 44u); // a sample a slice at least
    EXPECT_EQ(deeptest::bitDifference(a, b), "");
    // 880 slices scattered over up to 41 x 41 pixels: far over 1,000 pieces for the pixel.
    DefocusOptions tight = d;
    tight.limits.maxStepsPerPixel = 64 * 1000;
    const std::string e = thrownBy([&] { defocus(img, wideOpenLens(), tight); });
    EXPECT_NE(e.find("maxStepsPerPixel"), std::string::npos) << e;
}
