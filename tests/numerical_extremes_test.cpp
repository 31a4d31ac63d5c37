// Numerical extremes through every operation (docs/numerics.md): one image whose pixels each hold
// a sample at an extreme of alpha (0, 1e-30, 1 - 1e-7, 1), thickness (0, 1e-7, 1e6) and depth
// (1e-6, 1e30), hard surface or volume, full or half mask, alone or inside a half-transparent
// volume, over a background. Each operation must give finite values, alphas in [0, 1], the same
// bits on 1 and 2 threads, and agree with the analytic result or with the other routes to it.
#include "deep_builder.h"

#include <deep/collapse.h>
#include <deep/defocus.h>
#include <deep/flag_edit.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/recolor.h>
#include <deep/tidy.h>
#include <deep/transform.h>

#include "compare.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace deep;
using deeptest::makeImage;
using deeptest::S;

namespace {

constexpr float kAlphas[] = {0.0f, 1e-30f, 1.0f - 1e-7f, 1.0f};
constexpr float kThicknesses[] = {0.0f, 1e-7f, 1e6f};
constexpr float kDepths[] = {1e-6f, 1e30f};
constexpr Mask kLeftHalf = 0x0F0F0F0F0F0F0F0Full; // columns 0-3 of every row
constexpr int kWidth = 12;

struct Case {
    float alpha, thickness, depth;
    bool hard, halfMask, inVolume;
    std::string name() const {
        char s[160];
        std::snprintf(s, sizeof s, "alpha %g thickness %g depth %g %s %s%s", double(alpha),
                      double(thickness), double(depth), hard ? "hard" : "volume",
                      halfMask ? "half mask" : "full mask", inVolume ? " inside a volume" : "");
        return s;
    }
    float back() const { return depth + thickness; }
    // The background sits behind everything else of the pixel.
    float backgroundDepth() const { return 4.0f * (2.0f * back() + 1.0f); }
};

std::vector<Case> allCases() {
    std::vector<Case> cases;
    for (float a : kAlphas)
        for (float t : kThicknesses)
            for (float d : kDepths)
                for (bool hard : {false, true})
                    for (bool half : {false, true})
                        for (bool inVolume : {false, true})
                            cases.push_back({a, t, d, hard, half, inVolume});
    return cases;
}

// The sample under test: premultiplied colour (0.5, 0.25, 0) per unit alpha.
S testSample(const Case& c) {
    return {c.depth,
            c.back(),
            0.5f * c.alpha,
            0.25f * c.alpha,
            0.0f,
            c.alpha,
            c.halfMask ? kLeftHalf : kMaskFull,
            c.hard ? kFlagHardSurface : kFlagsNone};
}

// A half-transparent volume straddling the sample under test, from half its depth to twice its
// back.
S surroundingVolume(const Case& c) {
    return {0.5f * c.depth, 2.0f * c.back(), 0.0f, 0.0f, 0.2f, 0.5f};
}

// Blue, alpha 0.5, full mask, behind the rest.
S background(const Case& c) {
    return {c.backgroundDepth(), c.backgroundDepth(), 0.0f, 0.0f, 0.25f, 0.5f};
}

// A volume holdout of alpha 0.5 from a quarter of the sample's depth to three times its back.
S holdoutVolume(const Case& c) {
    return {0.25f * c.depth, 3.0f * c.back(), 0.0f, 0.0f, 0.0f, 0.5f};
}

template <class F>
deep::DeepImage imageOf(const std::vector<Case>& cases, F samplesOf) {
    std::vector<std::vector<S>> pixels;
    for (const Case& c : cases) pixels.push_back(samplesOf(c));
    const int height = int((cases.size() + kWidth - 1) / kWidth);
    pixels.resize(std::size_t(kWidth * height));
    return makeImage(kWidth, height, pixels);
}

struct Images {
    std::vector<Case> cases = allCases();
    DeepImage whole = imageOf(cases, [](const Case& c) {
        std::vector<S> s{testSample(c), background(c)};
        if (c.inVolume) s.push_back(surroundingVolume(c));
        return s;
    });
    DeepImage front = imageOf(cases, [](const Case& c) {
        std::vector<S> s{testSample(c)};
        if (c.inVolume) s.push_back(surroundingVolume(c));
        return s;
    });
    DeepImage back = imageOf(cases, [](const Case& c) { return std::vector<S>{background(c)}; });
    DeepImage holdoutMask =
        imageOf(cases, [](const Case& c) { return std::vector<S>{holdoutVolume(c)}; });
    int x(std::size_t i) const { return int(i) % kWidth; }
    int y(std::size_t i) const { return int(i) / kWidth; }
};

const Images& images() {
    static const Images im;
    return im;
}

struct Rgba {
    double r, g, b, a;
};

Rgba pixel(const FlatImage& f, int x, int y) {
    return {f.at(f.findChannel("R"), x, y), f.at(f.findChannel("G"), x, y),
            f.at(f.findChannel("B"), x, y), f.at(f.findChannel("A"), x, y)};
}

double largestDifference(const Rgba& p, const Rgba& q) {
    return std::max(
        {std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
}

// Finite colour and alpha, alpha in [0, 1], and premultiplied colour no larger than alpha allows
// (every sample's colour per unit alpha is at most 0.5).
void expectSane(const FlatImage& f, const char* what) {
    const Images& im = images();
    for (std::size_t i = 0; i < im.cases.size(); ++i) {
        const Rgba p = pixel(f, im.x(i), im.y(i));
        for (double v : {p.r, p.g, p.b, p.a})
            ASSERT_TRUE(std::isfinite(v)) << what << ": " << im.cases[i].name();
        EXPECT_GE(p.a, 0.0) << what << ": " << im.cases[i].name();
        EXPECT_LE(p.a, 1.0) << what << ": " << im.cases[i].name();
        for (double v : {p.r, p.g, p.b}) {
            EXPECT_GE(v, -1e-7) << what << ": " << im.cases[i].name();
            EXPECT_LE(v, 0.5 * p.a + 1e-6) << what << ": " << im.cases[i].name();
        }
    }
}

// Largest per-pixel difference between two flattens over every case, with the case it is at.
std::pair<double, std::string> worst(const FlatImage& a, const FlatImage& b) {
    const Images& im = images();
    std::pair<double, std::string> w{0.0, ""};
    for (std::size_t i = 0; i < im.cases.size(); ++i) {
        const double d = largestDifference(pixel(a, im.x(i), im.y(i)), pixel(b, im.x(i), im.y(i)));
        if (!(d <= w.first)) w = {d, im.cases[i].name()};
    }
    return w;
}

FlatImage flat(const DeepImage& image, int threads = 0, FlattenMode mode = FlattenMode::Analytic,
               int steps = 4) {
    FlattenOptions o;
    o.threads = threads;
    o.mode = mode;
    o.steps = steps;
    return flatten(image, o);
}

TEST(NumericalExtremes, FlattenMatchesTheClosedFormWithoutOverlap) {
    // A sample alone in front of the background: per covered subpixel alpha a + (1 - a) 0.5,
    // colour (0.5 a, 0.25 a, 0.25 (1 - a)); uncovered subpixels see the background alone.
    const Images& im = images();
    const FlatImage f = flat(im.whole);
    expectSane(f, "flatten");
    int checked = 0;
    for (std::size_t i = 0; i < im.cases.size(); ++i) {
        const Case& c = im.cases[i];
        if (c.inVolume) continue;
        const double a = c.alpha, cover = c.halfMask ? 0.5 : 1.0;
        const Rgba expected{cover * 0.5 * a, cover * 0.25 * a,
                            cover * 0.25 * (1 - a) + (1 - cover) * 0.25,
                            cover * (a + (1 - a) * 0.5) + (1 - cover) * 0.5};
        EXPECT_LE(largestDifference(pixel(f, im.x(i), im.y(i)), expected), 1e-7) << c.name();
        ++checked;
    }
    EXPECT_EQ(checked, 96);
}

// Front to back "over" of (alpha, premultiplied colour) layers.
struct Over {
    Rgba sum{0, 0, 0, 0};
    double t = 1;
    Over& add(double a, double r, double g, double b) {
        sum = {sum.r + t * r, sum.g + t * g, sum.b + t * b, sum.a + t * a};
        t *= 1 - a;
        return *this;
    }
};

TEST(NumericalExtremes, FlattenMatchesTheClosedFormOfAPointInsideAVolume) {
    // A point at depth d inside the volume [d / 2, 2 d] (alpha 0.5, blue 0.2): the volume's part
    // in front of it has alpha 1 - 0.5^(1/3) by the log law, the part behind 1 - 0.5^(2/3), each
    // with colour in proportion to its alpha; then the background.
    const Images& im = images();
    const FlatImage f = flat(im.whole);
    int checked = 0;
    for (std::size_t i = 0; i < im.cases.size(); ++i) {
        const Case& c = im.cases[i];
        if (!c.inVolume || c.thickness != 0.0f) continue;
        const double a = c.alpha, a1 = 1 - std::pow(0.5, 1.0 / 3), a2 = 1 - std::pow(0.5, 2.0 / 3);
        const Rgba in = Over{}
                            .add(a1, 0, 0, 0.4 * a1)
                            .add(a, 0.5 * a, 0.25 * a, 0)
                            .add(a2, 0, 0, 0.4 * a2)
                            .add(0.5, 0, 0, 0.25)
                            .sum;
        const Rgba out = Over{}.add(0.5, 0, 0, 0.2).add(0.5, 0, 0, 0.25).sum;
        const double cover = c.halfMask ? 0.5 : 1.0;
        const Rgba expected{cover * in.r + (1 - cover) * out.r, cover * in.g + (1 - cover) * out.g,
                            cover * in.b + (1 - cover) * out.b, cover * in.a + (1 - cover) * out.a};
        EXPECT_LE(largestDifference(pixel(f, im.x(i), im.y(i)), expected), 1e-6) << c.name();
        ++checked;
    }
    EXPECT_EQ(checked, 32);
}

TEST(NumericalExtremes, FlattenIsTheSameOnOneAndTwoThreadsAndNumericConverges) {
    const Images& im = images();
    const FlatImage one = flat(im.whole, 1), two = flat(im.whole, 2);
    EXPECT_EQ(worst(one, two).first, 0.0) << worst(one, two).second;
    const FlatImage numeric = flat(im.whole, 0, FlattenMode::Numeric, 256);
    expectSane(numeric, "numeric flatten");
    const auto w = worst(numeric, one);
    EXPECT_LE(w.first, 1e-5) << w.second; // measured 1.8e-6
}

TEST(NumericalExtremes, MergeOfTheTwoElementsFlattensAsTheWholePixel) {
    const Images& im = images();
    for (bool tidy : {false, true}) {
        MergeOptions o;
        o.tidy = tidy;
        o.threads = 1;
        const DeepImage merged = merge({&im.front, &im.back}, o);
        o.threads = 2;
        EXPECT_EQ(deeptest::bitDifference(merged, merge({&im.front, &im.back}, o)), "") << tidy;
        const FlatImage f = flat(merged);
        expectSane(f, tidy ? "merge --tidy" : "merge");
        const auto w = worst(f, flat(im.whole));
        EXPECT_LE(w.first, 1e-6) << (tidy ? "tidy: " : "") << w.second;
    }
}

TEST(NumericalExtremes, TidyKeepsTheFlattenedPixel) {
    const Images& im = images();
    TidyOptions o;
    o.threads = 1;
    TidyStats stats;
    const DeepImage t = tidy(im.whole, o, &stats);
    EXPECT_FALSE(stats.repaired()); // every value here is legal, however extreme
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(t, tidy(im.whole, o)), "");
    const FlatImage f = flat(t);
    expectSane(f, "tidy");
    const auto w = worst(f, flat(im.whole));
    EXPECT_LE(w.first, 1e-6) << w.second;
}

TEST(NumericalExtremes, HoldoutFlattensAsTheMergeWithAMatte) {
    const Images& im = images();
    HoldoutOptions o;
    o.threads = 1;
    const DeepImage held = holdout(im.whole, im.holdoutMask, o);
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(held, holdout(im.whole, im.holdoutMask, o)), "");
    DeepImage matte = im.holdoutMask;
    setMatte(matte, true);
    const FlatImage viaHoldout = flat(held);
    expectSane(viaHoldout, "holdout");
    const auto w = worst(viaHoldout, flat(merge({&im.whole, &matte})));
    EXPECT_LE(w.first, 1e-6) << w.second; // to float rounding (docs/compositing.md)
    // The holdout only removes light: nowhere brighter or more opaque than without it.
    const FlatImage plain = flat(im.whole);
    for (std::size_t i = 0; i < im.cases.size(); ++i) {
        const Rgba h = pixel(viaHoldout, im.x(i), im.y(i)), p = pixel(plain, im.x(i), im.y(i));
        EXPECT_LE(h.a, p.a + 1e-6) << im.cases[i].name();
        EXPECT_LE(h.b, p.b + 1e-6) << im.cases[i].name();
    }
}

TEST(NumericalExtremes, ExactCollapseKeepsTheFlattenedPixelAndOneSampleKeepsItsBoxFlatten) {
    const Images& im = images();
    CollapseOptions o = CollapseOptions::exact();
    o.threads = 1;
    const DeepImage exact = collapse(im.whole, o);
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(exact, collapse(im.whole, o)), "");
    FlatImage f = flat(exact);
    expectSane(f, "collapse exact");
    auto w = worst(f, flat(im.whole));
    EXPECT_LE(w.first, 1e-6) << w.second;

    // K = 1 stores the mean of the per-subpixel composites: the box-filtered pixel (collapse.h).
    CollapseOptions one = CollapseOptions::recommended();
    one.maxSamples = 1;
    const DeepImage single = collapse(im.whole, one);
    f = flat(single);
    expectSane(f, "collapse K = 1");
    w = worst(f, flat(im.whole));
    EXPECT_LE(w.first, 1e-6) << w.second;
}

TEST(NumericalExtremes, RecolorToItsOwnFlattenKeepsThePixels) {
    const Images& im = images();
    const FlatImage beauty = flat(im.whole);
    for (bool targetAlpha : {false, true}) {
        RecolorOptions o;
        o.targetAlpha = targetAlpha;
        o.threads = 1;
        RecolorStats stats;
        const DeepImage r = recolor(im.whole, beauty, o, &stats);
        EXPECT_EQ(stats.unreachedAlpha, 0u);
        o.threads = 2;
        EXPECT_EQ(deeptest::bitDifference(r, recolor(im.whole, beauty, o)), "") << targetAlpha;
        const FlatImage f = flat(r);
        expectSane(f, "recolor");
        const auto w = worst(f, beauty);
        EXPECT_LE(w.first, 1e-6) << (targetAlpha ? "target alpha: " : "") << w.second;
    }
}

TEST(NumericalExtremes, DefocusAndTransformStayFiniteAndInRange) {
    const Images& im = images();
    DefocusCamera camera;
    camera.focalLengthMm = 50;
    camera.fStop = 1.4;
    camera.focusDistance = 1.0; // depths 1e-6 are far in front of it, 1e30 far behind
    camera.imageWidthPx = kWidth;
    DefocusOptions o;
    o.maxRadiusPx = 2.0f;
    o.threads = 1;
    DefocusStats stats;
    const DeepImage d = defocus(im.whole, camera, o, &stats);
    EXPECT_EQ(stats.sanitisedValues, 0u);
    EXPECT_GT(stats.clampedSamples, 0u); // the extremes' circles of confusion are clamped
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(d, defocus(im.whole, camera, o)), "");
    expectSane(flat(d), "defocus");
    o.method = DefocusMethod::Gather;
    expectSane(flat(defocus(im.whole, camera, o)), "defocus gather");

    // Through a pinhole-like aperture every footprint is under a thousandth of a subpixel and
    // kept as it was: the pixels stay, overlapping volumes and stacks included.
    camera.fStop = 1e10;
    o.method = DefocusMethod::Scatter;
    const FlatImage before = flat(im.whole);
    auto w = worst(flat(defocus(im.whole, camera, o)), before);
    EXPECT_LE(w.first, 1e-6) << w.second;
    // Ten times that blur blends the one-subpixel footprint with the five-subpixel one by the
    // fraction of a subpixel (defocus.cpp, scaleA and scaleB): at most a few thousandths move.
    camera.fStop = 1e9;
    w = worst(flat(defocus(im.whole, camera, o)), before);
    EXPECT_LE(w.first, 2e-3) << w.second;

    // Identity: the same pixels; a half-pixel shift with box coverage: finite and in range.
    EXPECT_EQ(worst(flat(transform(im.whole, Affine2D{})), flat(im.whole)).first, 0.0);
    TransformOptions t;
    t.filter = TransformFilter::Box;
    const FlatImage shifted = flat(transform(im.whole, Affine2D::translate(0.5, 0.25), t));
    for (int c = 0; c < shifted.channelCount(); ++c) {
        if (shifted.channelNames()[std::size_t(c)] == "Z") continue;
        for (std::size_t p = 0; p < shifted.pixelCount(); ++p) {
            const float v = shifted.plane(c)[p];
            ASSERT_TRUE(std::isfinite(v));
            EXPECT_GE(v, -1e-7f);
            EXPECT_LE(v, 1.0f + 1e-6f);
        }
    }
}

} // namespace
