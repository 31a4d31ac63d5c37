#include <deep/sample_split.h>

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>

using namespace deep;

namespace {

struct Composite {
    double alpha, color;
};

// Cuts a sample (alpha a, colour c over [zf, zb]) at z and composites front over back.
Composite cutAndRejoin(double a, double c, bool hard, double zf, double zb, double z) {
    const SplitAlpha f = splitSample(a, hard, zf, zb, zf, z);
    const SplitAlpha b = splitSample(a, hard, zf, zb, z, zb);
    return {f.alpha + (1 - f.alpha) * b.alpha,
            c * f.colorFactor + (1 - f.alpha) * c * b.colorFactor};
}

} // namespace

TEST(SampleSplit, DepthFraction) {
    EXPECT_EQ(depthFraction(1, 3, 0), 0.0);
    EXPECT_EQ(depthFraction(1, 3, 2), 0.5);
    EXPECT_EQ(depthFraction(1, 3, 5), 1.0);
    // A point sample is a step that is 1 from its depth on.
    EXPECT_EQ(depthFraction(2, 2, 1.999), 0.0);
    EXPECT_EQ(depthFraction(2, 2, 2), 1.0);
    EXPECT_EQ(depthFraction(2, 2, 7), 1.0);
}

TEST(SampleSplit, OpenExrHalvesOfAVolume) {
    // OpenEXR's worked example: alpha 0.5 split in halves gives 1 - sqrt(0.5) in front.
    const SplitAlpha front = splitSample(0.5, false, 1, 3, 1, 2);
    const SplitAlpha back = splitSample(0.5, false, 1, 3, 2, 3);
    EXPECT_NEAR(front.alpha, 1 - std::sqrt(0.5), 1e-15);
    EXPECT_NEAR(front.alpha, 0.29289321881345254, 1e-15);
    EXPECT_NEAR(back.alpha, front.alpha, 1e-15);
    EXPECT_NEAR(front.colorFactor, front.alpha / 0.5, 1e-15);
    const Composite r = cutAndRejoin(0.5, 0.4, false, 1, 3, 2);
    EXPECT_NEAR(r.alpha, 0.5, 1e-7);
    EXPECT_NEAR(r.color, 0.4, 1e-7);
}

TEST(SampleSplit, LinearHalvesUnUnder) {
    const SplitAlpha front = splitSample(0.5, true, 1, 3, 1, 2);
    const SplitAlpha back = splitSample(0.5, true, 1, 3, 2, 3);
    EXPECT_DOUBLE_EQ(front.alpha, 0.25);
    EXPECT_DOUBLE_EQ(front.colorFactor, 0.5);
    // (A(3) - A(2)) / (1 - A(2)) = 0.25 / 0.75.
    EXPECT_DOUBLE_EQ(back.alpha, 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(back.colorFactor, 0.5 / 0.75);
    const Composite r = cutAndRejoin(0.5, 0.4, true, 1, 3, 2);
    EXPECT_NEAR(r.alpha, 0.5, 1e-7);
    EXPECT_NEAR(r.color, 0.4, 1e-7);
}

TEST(SampleSplit, RejoinIsExactEverywhere) {
    for (bool hard : {false, true})
        for (double a : {0.0, 1e-30, 1e-7, 0.1, 0.5, 0.9, 1 - 1e-7, 1.0})
            for (double z : {1.0, 1.001, 1.7, 2.5, 2.999, 3.0}) {
                const Composite r = cutAndRejoin(a, 0.25, hard, 1, 3, z);
                EXPECT_NEAR(r.alpha, a, 1e-7) << "a " << a << " z " << z << " hard " << hard;
                EXPECT_NEAR(r.color, 0.25, 1e-7) << "a " << a << " z " << z << " hard " << hard;
            }
}

TEST(SampleSplit, ThreeWayCutRejoins) {
    // Cutting at two depths and compositing the three parts front to back gives the whole.
    for (bool hard : {false, true}) {
        const double a = 0.8, c = 0.6;
        double alpha = 0, color = 0;
        const double cuts[] = {0, 1.2, 4.5, 10};
        for (int k = 0; k < 3; ++k) {
            const SplitAlpha p = splitSample(a, hard, 0, 10, cuts[k], cuts[k + 1]);
            color += (1 - alpha) * c * p.colorFactor;
            alpha += (1 - alpha) * p.alpha;
        }
        EXPECT_NEAR(alpha, a, 1e-12);
        EXPECT_NEAR(color, c, 1e-12);
    }
}

TEST(SampleSplit, AlphaZeroIsPureEmission) {
    for (bool hard : {false, true}) {
        const SplitAlpha p = splitSample(0.0, hard, 0, 4, 1, 2);
        EXPECT_EQ(p.alpha, 0.0);
        EXPECT_DOUBLE_EQ(p.colorFactor, 0.25);
    }
}

TEST(SampleSplit, OpaqueVolumeIsKeptWhole) {
    const SplitAlpha front = splitSample(1.0, false, 0, 4, 0, 1);
    const SplitAlpha back = splitSample(1.0, false, 0, 4, 1, 4);
    EXPECT_EQ(front.alpha, 1.0);
    EXPECT_EQ(front.colorFactor, 1.0);
    EXPECT_EQ(back.alpha, 1.0);
    EXPECT_EQ(back.colorFactor, 1.0);
}

TEST(SampleSplit, OpaqueHardSurfaceRamps) {
    const SplitAlpha front = splitSample(1.0, true, 0, 4, 0, 1);
    const SplitAlpha back = splitSample(1.0, true, 0, 4, 1, 4);
    EXPECT_DOUBLE_EQ(front.alpha, 0.25);
    EXPECT_DOUBLE_EQ(front.colorFactor, 0.25);
    EXPECT_DOUBLE_EQ(back.alpha, 1.0);
    EXPECT_DOUBLE_EQ(back.colorFactor, 1.0);
    EXPECT_EQ(splitFraction(1.0, true, 1.0, 1.0).alpha, 0.0);
}

TEST(SampleSplit, TinyAlphaDoesNotUnderflow) {
    // Below FLT_MIN: linear; just above, the expm1/log1p form still keeps every digit.
    const SplitAlpha tiny = splitSample(1e-30, false, 0, 1, 0, 0.5);
    EXPECT_DOUBLE_EQ(tiny.alpha, 0.5e-30);
    EXPECT_DOUBLE_EQ(tiny.colorFactor, 0.5);
    const SplitAlpha small = splitSample(1e-20, false, 0, 1, 0, 0.5);
    EXPECT_GT(small.alpha, 0.0);
    EXPECT_NEAR(small.alpha / 0.5e-20, 1.0, 1e-12);
    EXPECT_LT(FLT_MIN, 1e-20);
}

TEST(SampleSplit, NearlyOpaqueVolume) {
    const double a = 1 - 1e-7;
    const SplitAlpha half = splitSample(a, false, 0, 2, 0, 1);
    EXPECT_NEAR(half.alpha, 1 - std::sqrt(1 - a), 1e-15);
    EXPECT_NEAR(half.alpha, 1 - std::sqrt(1e-7), 1e-12);
    EXPECT_LT(half.alpha, 1.0);
}

TEST(SampleSplit, ZeroThicknessIsAStep) {
    for (bool hard : {false, true}) {
        const SplitAlpha whole = splitSample(0.5, hard, 2, 2, 1, 3);
        EXPECT_EQ(whole.alpha, 0.5);
        EXPECT_EQ(whole.colorFactor, 1.0);
        // Half-open at the front: (1, 2] holds it, (2, 3] does not.
        EXPECT_EQ(splitSample(0.5, hard, 2, 2, 1, 2).alpha, 0.5);
        EXPECT_EQ(splitSample(0.5, hard, 2, 2, 2, 3).alpha, 0.0);
        EXPECT_EQ(splitSample(0.5, hard, 2, 2, 2.5, 3).colorFactor, 0.0);
    }
}

TEST(SampleSplit, EmptyAndOutsideRanges) {
    EXPECT_EQ(splitSample(0.5, false, 1, 3, 2, 2).alpha, 0.0);
    EXPECT_EQ(splitSample(0.5, false, 1, 3, 2.5, 2).alpha, 0.0);
    EXPECT_EQ(splitSample(0.5, false, 1, 3, 5, 6).alpha, 0.0);
    EXPECT_EQ(splitSample(0.5, true, 1, 3, -2, 0).colorFactor, 0.0);
    // A range covering the whole sample gives it back unchanged.
    const SplitAlpha all = splitSample(0.3, false, 1, 3, 0, 9);
    EXPECT_NEAR(all.alpha, 0.3, 1e-15);
    EXPECT_NEAR(all.colorFactor, 1.0, 1e-15);
}

TEST(SampleSplit, AlphaIsClamped) {
    EXPECT_EQ(splitSample(1.5, false, 0, 1, 0, 0.5).alpha, 1.0);
    EXPECT_EQ(splitSample(-0.5, true, 0, 1, 0, 0.5).alpha, 0.0);
}
