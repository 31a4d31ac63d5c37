// collapse(image): the integrity guarantees on random and dense generated inputs, the structural
// invariants (masks, depths, layering), threads, channels and keys read from the image.
#include "collapse_fixtures.h"
#include "compare.h"
#include "ops_fixtures.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace deep;
using deeptest::box;
using deeptest::channel;
using deeptest::denseImage;
using deeptest::DenseOptions;

namespace {

std::vector<Channel> rgba() {
    return {channel("R"), channel("G"), channel("B"), channel("A")};
}

bool meets(float lo1, float hi1, float lo2, float hi2) { // as the kernel sees two ranges
    return !(hi1 <= lo2 || hi2 <= lo1) || (lo1 == lo2 && hi1 == hi2);
}

// The bound of collapse.h for one pixel, given every subpixel's output samples are pairwise
// apart in depth: mean over subpixels of n * (colour + alpha tolerance), n = samples covering it.
double pixelBound(const DeepImage& out, std::size_t p, double colorTol, double alphaTol) {
    const SampleRange r = out.samples(p);
    double sum = 0.0;
    for (int s = 0; s < 64; ++s) {
        int n = 0;
        for (std::size_t k = r.begin; k < r.end(); ++k) n += coversSubpixel(out.masks()[k], s);
        sum += n * (colorTol + alphaTol);
    }
    return sum / 64.0;
}

void expectStructure(const DeepImage& in, const DeepImage& out) {
    EXPECT_EQ(deeptest::collapseStructureProblem(in, out), "");
}

} // namespace

TEST(Collapse, ExactOnRandomImages) {
    // Random masks, flags (additive and partial counts too), volumes, points and coincident
    // depths: with the default (exact) options the flattened image does not change.
    for (unsigned seed = 1; seed <= 6; ++seed) {
        const DeepImage in = deeptest::randomImage(box(0, 0, 15, 15), rgba(), seed, 8);
        CollapseStats stats;
        const DeepImage out = collapse(in, {}, &stats);
        EXPECT_LE(flattenDifference(in, out).max, 2e-7) << "seed " << seed;
        EXPECT_EQ(stats.inputSamples, in.sampleCount());
        EXPECT_EQ(stats.outputSamples, out.sampleCount());
        EXPECT_LE(out.sampleCount(), in.sampleCount());
        expectStructure(in, out);
    }
}

TEST(Collapse, ExactOnDenseImagesMergesAndChangesNothing) {
    for (bool half : {false, true}) {
        DenseOptions d;
        d.halfChannels = half;
        const DeepImage in = denseImage(d);
        const DeepImage out = collapse(in);
        // The flat, untextured surface merges; the tilted ones (a depth per subpixel) cannot.
        EXPECT_LT(out.sampleCount(), in.sampleCount() * 9 / 10);
        EXPECT_LE(flattenDifference(in, out).max, 2e-7);
        expectStructure(in, out);
    }
}

TEST(Collapse, TolerancesStayWithinTheBound) {
    // Layered input: the samples of one subpixel never meet in depth, so the bound applies.
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
        DenseOptions d;
        d.seed = seed;
        d.layered = true;
        const DeepImage in = denseImage(d);
        for (float tol : {0.01f, 0.05f, 0.2f}) {
            CollapseOptions o;
            o.depthTolerance = 1.0f; // a whole band: the value keys decide
            o.colorTolerance = tol;
            o.alphaTolerance = tol;
            const DeepImage out = collapse(in, o);
            EXPECT_LT(out.sampleCount(), in.sampleCount());
            // The premise: output samples covering a subpixel are apart in depth.
            for (std::size_t p = 0; p < out.pixelCount(); ++p) {
                const SampleRange r = out.samples(p);
                for (std::size_t i = r.begin; i < r.end(); ++i)
                    for (std::size_t j = i + 1; j < r.end(); ++j)
                        if (effectiveMask(out.masks()[i]) & effectiveMask(out.masks()[j]))
                            ASSERT_FALSE(meets(out.zFront()[i], out.zBack()[i], out.zFront()[j],
                                               out.zBack()[j]));
            }
            FlattenOptions fo;
            fo.depth = false;
            const FlatImage a = flatten(in, fo), b = flatten(out, fo);
            double worst = 0.0;
            for (std::size_t p = 0; p < in.pixelCount(); ++p) {
                double e = 0.0;
                for (int c = 0; c < a.channelCount(); ++c)
                    e = std::max(e, std::fabs(double(a.plane(c)[p]) - double(b.plane(c)[p])));
                ASSERT_LE(e, pixelBound(out, p, tol, tol) + 1e-6)
                    << "pixel " << p << " tolerance " << tol;
                worst = std::max(worst, e);
            }
            EXPECT_GT(worst, 0.0) << "tolerance " << tol; // something was approximated
            expectStructure(in, out);
        }
    }
}

TEST(Collapse, TheLimitIsMetAndItsErrorIsBoundedByTheMeasuredCosts) {
    const DeepImage in = denseImage({});
    for (int k : {1, 2, 4}) {
        CollapseOptions o;
        o.maxSamples = k;
        o.volumeBins = false; // their change is not measured (docs/collapse.md, "Volume bins")
        CollapseStats stats;
        const DeepImage out = collapse(in, o, &stats);
        for (std::size_t p = 0; p < out.pixelCount(); ++p)
            ASSERT_LE(out.sampleCount(p), std::uint32_t(k));
        EXPECT_EQ(stats.pixelsOverLimit, 0u);
        EXPECT_GT(stats.limitMerges, 0u);
        EXPECT_LE(flattenDifference(in, out).max, stats.maxMergeCost + 1e-6) << "K " << k;
        expectStructure(in, out);
    }
}

TEST(Collapse, ThreadCountDoesNotChangeTheBits) {
    const DeepImage in = denseImage({});
    CollapseOptions o;
    o.depthTolerance = 0.05f;
    o.alphaTolerance = 0.05f;
    o.colorTolerance.reset();
    o.maxSamples = 3;
    o.threads = 1;
    const DeepImage one = collapse(in, o);
    o.threads = 2;
    EXPECT_EQ(deeptest::bitDifference(one, collapse(in, o)), "");
}

TEST(Collapse, LegacyImagesStayLegacy) {
    DeepImage in = deeptest::randomImage(box(0, 0, 7, 7), rgba(), 3, 6);
    for (std::size_t k = 0; k < in.sampleCount(); ++k) {
        in.masks()[k] = 0;
        in.flags()[k] = 0;
    }
    in.setHasMasks(false);
    CollapseOptions o;
    o.depthTolerance = 1.0f;
    o.colorTolerance.reset();
    o.alphaTolerance.reset();
    const DeepImage out = collapse(in, o);
    EXPECT_FALSE(out.hasMasks());
    EXPECT_LT(out.sampleCount(), in.sampleCount());
    for (std::size_t k = 0; k < out.sampleCount(); ++k) EXPECT_EQ(out.masks()[k], 0u);
}

TEST(Collapse, IdKeyReadsTheIdChannelAndUintChannelsAreCarried) {
    // Two objects at one depth, each on half the pixel, same colour: by id they stay apart.
    std::vector<Channel> ch = rgba();
    ch.push_back(channel("id", ChannelType::Uint));
    std::vector<deeptest::TestSample> samples;
    for (int s = 0; s < 64; ++s) {
        deeptest::TestSample t;
        t.zf = t.zb = 2.0f;
        t.mask = Mask(1) << s;
        t.flags = kFlagHardSurface;
        t.values = {0.5, 0.5, 0.5, 1.0, double((kMaskLeftHalf >> s) & 1u ? 7 : 9)};
        samples.push_back(t);
    }
    const DeepImage in = deeptest::buildImage(box(0, 0, 0, 0), ch, samples);
    CollapseOptions o;
    EXPECT_EQ(collapse(in, o).sampleCount(), 1u);
    o.byId = true;
    EXPECT_THROW(collapse(in, o), Error); // no id channel named
    o.idChannel = "nope";
    EXPECT_THROW(collapse(in, o), Error);
    o.idChannel = "id";
    const DeepImage out = collapse(in, o);
    ASSERT_EQ(out.sampleCount(), 2u);
    for (std::size_t k = 0; k < 2; ++k)
        EXPECT_EQ(out.masks()[k], out.uintData(4)[k] == 7 ? kMaskLeftHalf : kMaskRightHalf);
    o.normalTolerance = 10.0f;
    EXPECT_THROW(collapse(in, o), Error); // no N.x, N.y, N.z
}

TEST(Collapse, InvalidAndAdditiveSamplesAreCopiedUnchanged) {
    std::vector<deeptest::TestSample> samples;
    auto add = [&](float zf, float zb, double a, Flags f) {
        deeptest::TestSample t;
        t.zf = zf;
        t.zb = zb;
        t.flags = f;
        t.values = {a / 2, a / 2, a / 2, a};
        samples.push_back(t);
    };
    add(1, 1, 0.5, kFlagHardSurface);
    add(1, 1, 0.5, kFlagHardSurface);
    add(2, 1, 0.5, 0);                      // reversed
    add(NAN, 3, 0.5, 0);                    // NaN depth
    add(4, 4, 1.5, kFlagHardSurface);       // alpha out of range
    add(5, 5, 0.5, kFlagAdditive | 0x4000); // additive
    const DeepImage in = deeptest::buildImage(box(0, 0, 0, 0), rgba(), samples);
    CollapseStats stats;
    const DeepImage out = collapse(in, {}, &stats);
    EXPECT_EQ(out.sampleCount(), 5u); // the two equal samples merge
    EXPECT_EQ(stats.copiedSamples, 4u);
    EXPECT_EQ(out.state(), DeepState::Messy);
    EXPECT_LE(flattenDifference(in, out).max, 2e-7);
}
