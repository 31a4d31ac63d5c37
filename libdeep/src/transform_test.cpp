#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/transform.h>

#include "compare.h"
#include "deep_builder.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

#include <random>

using namespace deep;
using deeptest::box;
using deeptest::makeImage;
using deeptest::makePixel;
using deeptest::S;

namespace {

constexpr Mask kColumn0 = 0x0101010101010101ULL, kColumn7 = 0x8080808080808080ULL;
constexpr Mask kRow0 = 0x00000000000000FFULL; // sy = 0, the bottom row

std::vector<Channel> rgbaId() {
    return {deeptest::channel("R"), deeptest::channel("A"),
            deeptest::channel("id", ChannelType::Uint)};
}

// Random samples with strictly increasing depths in every pixel (so that a sort by depth has no
// ties to reorder) and random masks, including 0, full and NaN bit patterns.
DeepImage sortedRandomImage(const Box2i& window, unsigned seed) {
    std::mt19937 rng(seed);
    auto pick = [&](int n) { return int(std::uniform_int_distribution<int>(0, n - 1)(rng)); };
    std::vector<deeptest::TestSample> samples;
    for (int y = window.min.y; y <= window.max.y; ++y)
        for (int x = window.min.x; x <= window.max.x; ++x) {
            float z = 1.0f + pick(4);
            for (int k = pick(4); k > 0; --k) {
                deeptest::TestSample s;
                s.x = x, s.y = y;
                s.zf = z;
                s.zb = pick(2) ? z : z + 0.25f;
                z = s.zb + 0.5f + pick(3);
                const Mask masks[] = {0,
                                      kMaskFull,
                                      kMaskLeftHalf,
                                      Mask(1) << pick(64),
                                      (Mask(rng()) << 32) | Mask(rng()),
                                      0x7FF0000000000001ULL};
                s.mask = masks[pick(6)];
                s.flags = Flags(pick(4));
                const double a = (pick(8) + 1) / 8.0;
                s.values = {a * 0.5, a, double(pick(5))};
                samples.push_back(s);
            }
        }
    DeepImage image = deeptest::buildImage(window, rgbaId(), samples);
    image.setHasMasks(true);
    return image;
}

FlatImage flat(const DeepImage& image) {
    FlattenOptions o;
    o.depth = false;
    return flatten(image, o);
}

double planeSum(const FlatImage& f, const std::string& name) {
    const int c = f.findChannel(name);
    double sum = 0;
    for (std::size_t i = 0; i < f.pixelCount(); ++i) sum += f.plane(c)[i];
    return sum;
}

using Frags = std::vector<std::pair<Mask, Flags>>;

// One sample with mask m, or none when m is 0.
Frags oneOrNone(Mask m) {
    return m ? Frags{{m, 0}} : Frags{};
}

// Samples of pixel (x, y) as (mask, flags) pairs, in order.
Frags masksAt(const DeepImage& image, int x, int y) {
    std::vector<std::pair<Mask, Flags>> out;
    if (!image.contains(x, y)) return out;
    const SampleRange r = image.samples(x, y);
    for (std::size_t k = r.begin; k < r.end(); ++k)
        out.push_back({image.masks()[k], image.flags()[k]});
    return out;
}

} // namespace

TEST(Affine2D, RotationsByQuarterTurnsAreExact) {
    const Affine2D r = Affine2D::rotate(90, 0.5, 0.5);
    EXPECT_EQ(r.a, 0.0);
    EXPECT_EQ(r.b, 1.0);
    EXPECT_EQ(r.d, -1.0);
    EXPECT_EQ(r.e, 0.0);
    EXPECT_EQ(r.c, 0.0);
    EXPECT_EQ(r.f, 1.0);
    const Affine2D back = Affine2D::rotate(-270, 0.5, 0.5);
    EXPECT_EQ(back.a, r.a);
    EXPECT_EQ(back.b, r.b);
    const Affine2D id = r.after(Affine2D::rotate(-90, 0.5, 0.5));
    EXPECT_EQ(id.a, 1.0);
    EXPECT_EQ(id.b, 0.0);
    EXPECT_EQ(id.c, 0.0);
    EXPECT_EQ(id.f, 0.0);
    // Counter-clockwise on screen: the point right of the centre goes above it (smaller y).
    const Affine2D q = Affine2D::rotate(30, 0, 0);
    EXPECT_NEAR(q.a * 1 + q.c, std::cos(M_PI / 6), 1e-15);
    EXPECT_NEAR(q.d * 1 + q.f, -0.5, 1e-15);
}

TEST(Affine2D, InverseAndSingular) {
    const Affine2D m{2, 1, 3, -1, 4, 5};
    const Affine2D id = m.after(m.inverse());
    EXPECT_NEAR(id.a, 1, 1e-15);
    EXPECT_NEAR(id.b, 0, 1e-15);
    EXPECT_NEAR(id.c, 0, 1e-14);
    EXPECT_NEAR(id.e, 1, 1e-15);
    EXPECT_THROW((Affine2D{1, 2, 0, 2, 4, 0}.inverse()), Error);
    EXPECT_THROW((Affine2D{NAN, 0, 0, 0, 1, 0}.inverse()), Error);
    EXPECT_THROW(transform(makePixel({{}}), Affine2D::scale(0, 1, 0, 0)), Error);
}

TEST(Transform, OutputWindowIsTheTransformedBoundingBox) {
    EXPECT_EQ(transformedWindow(box(0, 0, 3, 1), Affine2D::translate(2, -1)), box(2, -1, 5, 0));
    EXPECT_EQ(transformedWindow(box(0, 0, 3, 1), Affine2D::translate(2.5, 0)), box(2, 0, 6, 1));
    EXPECT_EQ(transformedWindow(box(0, 0, 3, 1), Affine2D::scale(2, 2, 0, 0)), box(0, 0, 7, 3));
    EXPECT_EQ(transformedWindow(box(0, 0, 3, 1), Affine2D::rotate(90, 0, 0)), box(0, -4, 1, -1));
}

TEST(Transform, IntegerTranslationIsBitExactAndReversible) {
    const DeepImage image = deeptest::randomImage(box(-3, 2, 12, 9), rgbaId(), 7);
    const DeepImage moved = transform(image, Affine2D::translate(5, -4));
    ASSERT_EQ(moved.dataWindow(), box(2, -2, 17, 5));
    EXPECT_EQ(moved.sampleCount(), image.sampleCount());
    for (int y = 2; y <= 9; ++y)
        for (int x = -3; x <= 12; ++x) {
            const SampleRange a = image.samples(x, y), b = moved.samples(x + 5, y - 4);
            ASSERT_EQ(a.count, b.count);
            for (std::uint32_t k = 0; k < a.count; ++k) {
                EXPECT_EQ(moved.masks()[b.begin + k], image.masks()[a.begin + k]);
                EXPECT_EQ(moved.flags()[b.begin + k], image.flags()[a.begin + k]);
                EXPECT_EQ(moved.uintData(2)[b.begin + k], image.uintData(2)[a.begin + k]);
            }
        }
    for (TransformFilter f : {TransformFilter::Nearest, TransformFilter::Box}) {
        TransformOptions o;
        o.filter = f;
        const DeepImage back = transform(transform(image, Affine2D::translate(5, -4), o),
                                         Affine2D::translate(-5, 4), o);
        EXPECT_EQ(deeptest::bitDifference(back, image), "") << toString(f);
    }
}

TEST(Transform, HalfPixelTranslationSplitsAFullPixelInTwoHalves) {
    for (Mask full : {kMaskEmpty, kMaskFull}) {
        const DeepImage image = makePixel({{2, 2, 0.8f, 0.4f, 0.2f, 1.0f, full, kFlagHardSurface}});
        const DeepImage moved = transform(image, Affine2D::translate(0.5, 0));
        ASSERT_EQ(moved.dataWindow(), box(0, 0, 1, 0));
        EXPECT_EQ(masksAt(moved, 0, 0), (Frags{{kMaskRightHalf, kFlagHardSurface}}));
        EXPECT_EQ(masksAt(moved, 1, 0), (Frags{{kMaskLeftHalf, kFlagHardSurface}}));
        const FlatImage f = flat(moved);
        for (int x = 0; x < 2; ++x) {
            EXPECT_FLOAT_EQ(f.at(f.findChannel("A"), x, 0), 0.5f);
            EXPECT_FLOAT_EQ(f.at(f.findChannel("R"), x, 0), 0.4f);
        }
        const FlatImage before = flat(image);
        for (const char* c : {"R", "G", "B", "A"})
            EXPECT_NEAR(planeSum(f, c), planeSum(before, c), 1e-7) << c;
        EXPECT_TRUE(moved.hasMasks());
    }
    // Vertically: down by half a pixel, the top half of the pixel below holds the sample.
    const DeepImage v = transform(makePixel({{1, 1, 0, 0, 0, 0.5f}}), Affine2D::translate(0, 0.5));
    EXPECT_EQ(masksAt(v, 0, 0), (Frags{{kMaskBottomHalf, 0}}));
    EXPECT_EQ(masksAt(v, 0, 1), (Frags{{kMaskTopHalf, 0}}));
}

TEST(Transform, EighthPixelTranslationShiftsMaskBitsByOneColumnOrRow) {
    std::mt19937_64 rng(3);
    for (int i = 0; i < 200; ++i) {
        const Mask m = rng() | 1; // never 0
        const DeepImage image = makePixel({{1, 1, 0, 0, 0, 1, m, 0}});
        const DeepImage right = transform(image, Affine2D::translate(0.125, 0));
        const Mask stay = (m & ~kColumn7) << 1, cross = (m & kColumn7) >> 7;
        ASSERT_EQ(right.dataWindow(), box(0, 0, 1, 0));
        EXPECT_EQ(masksAt(right, 0, 0), oneOrNone(stay));
        EXPECT_EQ(masksAt(right, 1, 0), oneOrNone(cross));
        // Down on screen is towards lower sy; the bottom row moves to the top row below.
        const DeepImage down = transform(image, Affine2D::translate(0, 0.125));
        const Mask keep = (m & ~kRow0) >> 8, below = (m & kRow0) << 56;
        EXPECT_EQ(masksAt(down, 0, 0), oneOrNone(keep));
        EXPECT_EQ(masksAt(down, 0, 1), oneOrNone(below));
    }
}

TEST(Transform, SubpixelTranslationsAreReversible) {
    const DeepImage image = sortedRandomImage(box(0, 0, 9, 6), 11);
    for (TransformFilter f : {TransformFilter::Nearest, TransformFilter::Box}) {
        TransformOptions o;
        o.filter = f;
        const DeepImage there = transform(image, Affine2D::translate(0.375, -1.625), o);
        EXPECT_GT(there.sampleCount(), image.sampleCount());
        const DeepImage back = transform(there, Affine2D::translate(-0.375, 1.625), o);
        // The window grew by the pixels the fragments passed through: those are empty, and
        // inside every bit is back.
        ASSERT_TRUE(back.dataWindow().intersects(image.dataWindow()));
        for (int y = back.dataWindow().min.y; y <= back.dataWindow().max.y; ++y)
            for (int x = back.dataWindow().min.x; x <= back.dataWindow().max.x; ++x)
                if (!image.contains(x, y)) EXPECT_EQ(back.sampleCount(x, y), 0u);
        for (int y = 0; y <= 6; ++y)
            for (int x = 0; x <= 9; ++x) {
                const SampleRange a = image.samples(x, y), b = back.samples(x, y);
                ASSERT_EQ(a.count, b.count) << x << "," << y << " " << toString(f);
                for (std::uint32_t k = 0; k < a.count; ++k) {
                    // A split legacy sample (mask 0) comes back as the full mask: the same
                    // coverage, but the intermediate image cannot remember the 0.
                    const Mask m = image.masks()[a.begin + k];
                    EXPECT_EQ(back.masks()[b.begin + k], m == kMaskEmpty ? kMaskFull : m);
                    EXPECT_EQ(back.flags()[b.begin + k], image.flags()[a.begin + k]);
                    EXPECT_EQ(back.zFront()[b.begin + k], image.zFront()[a.begin + k]);
                    EXPECT_EQ(back.channelData(0)[b.begin + k], image.channelData(0)[a.begin + k]);
                }
            }
    }
}

TEST(Transform, IdentityKeepsEveryBit) {
    const DeepImage image = deeptest::randomImage(box(-2, -1, 6, 4), rgbaId(), 21);
    EXPECT_EQ(deeptest::bitDifference(transform(image, Affine2D()), image), "");
}

TEST(Transform, QuarterTurnMapsEveryMaskBitToItsRotatedBit) {
    // About the pixel's centre, counter-clockwise: (sx, sy) -> (7 - sy, sx).
    for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
            const DeepImage image = makePixel({{1, 1, 0, 0, 0, 1, subpixelBit(sx, sy), 0}});
            const DeepImage r = transform(image, Affine2D::rotate(90, 0.5, 0.5));
            ASSERT_EQ(r.dataWindow(), box(0, 0, 0, 0));
            EXPECT_EQ(masksAt(r, 0, 0), (Frags{{subpixelBit(7 - sy, sx), 0}})) << sx << "," << sy;
            const DeepImage cw = transform(image, Affine2D::rotate(-90, 0.5, 0.5));
            EXPECT_EQ(masksAt(cw, 0, 0), (Frags{{subpixelBit(sy, 7 - sx), 0}}));
        }
    // A 2 x 2 image about its centre: the top-left pixel goes to the bottom-left, masks turn too.
    const DeepImage image = makeImage(2, 2, {{{1, 1, 1, 0, 0, 1, kMaskLeftHalf, 0}}, {}, {}, {}});
    const DeepImage r = transform(image, Affine2D::rotate(90, 1, 1));
    EXPECT_EQ(r.dataWindow(), box(0, 0, 1, 1));
    EXPECT_EQ(masksAt(r, 0, 1), (Frags{{kMaskBottomHalf, 0}}));
    EXPECT_EQ(r.sampleCount(), 1u);
    // Four quarter turns give the image back, bit for bit, with either filter.
    const DeepImage random = deeptest::randomImage(box(0, 0, 5, 5), rgbaId(), 4);
    for (TransformFilter f : {TransformFilter::Nearest, TransformFilter::Box}) {
        TransformOptions o;
        o.filter = f;
        DeepImage t = random;
        for (int i = 0; i < 4; ++i) t = transform(t, Affine2D::rotate(90, 3, 3), o);
        EXPECT_EQ(deeptest::bitDifference(t, random), "") << toString(f);
    }
}

TEST(Transform, ScalingUpPointSamplesMasks) {
    const DeepImage image =
        makePixel({{1, 1, 1, 0, 0, 1, kMaskLeftHalf, 0}, {2, 2, 0, 1, 0, 1, 0, 0}});
    const DeepImage big = transform(image, Affine2D::scale(2, 2, 0, 0));
    ASSERT_EQ(big.dataWindow(), box(0, 0, 1, 1));
    for (int y = 0; y < 2; ++y) {
        // The left half of the input is the whole left column of the output; legacy stays 0.
        EXPECT_EQ(masksAt(big, 0, y), (Frags{{kMaskFull, 0}, {0, 0}}));
        EXPECT_EQ(masksAt(big, 1, y), (Frags{{0, 0}}));
    }
    // Mirroring about the pixel centre swaps left and right halves exactly.
    const DeepImage mirrored = transform(image, Affine2D::scale(-1, 1, 0.5, 0.5));
    EXPECT_EQ(masksAt(mirrored, 0, 0), (Frags{{kMaskRightHalf, 0}, {0, 0}}));
}

TEST(Transform, PixelsFedBySeveralInputsAreSortedByDepth) {
    const DeepImage image =
        makeImage(2, 1, {{{5, 5, 1, 0, 0, 1}}, {{1, 1, 0, 1, 0, 1}, {3, 3, 0, 0, 1, 1}}});
    const DeepImage moved = transform(image, Affine2D::translate(0.5, 0));
    const SampleRange r = moved.samples(1, 0);
    ASSERT_EQ(r.count, 3u);
    EXPECT_EQ(moved.zFront()[r.begin], 1.0f);
    EXPECT_EQ(moved.zFront()[r.begin + 1], 3.0f);
    EXPECT_EQ(moved.zFront()[r.begin + 2], 5.0f);
    // The z = 5 sample came from the pixel on the left: it covers the output's left half.
    EXPECT_EQ(moved.masks()[r.begin + 2], kMaskLeftHalf);
    EXPECT_EQ(moved.masks()[r.begin], kMaskRightHalf);
    EXPECT_GE(int(moved.state()), int(DeepState::Sorted));
}

TEST(Transform, BoxGivesPartialCoverageCountsThatFlattenToTheArea) {
    // An opaque pixel moved by 1/16: the edge subpixels are half covered.
    const DeepImage image = makePixel({{1, 1, 1, 0, 0, 1, 0, kFlagHardSurface}});
    TransformOptions o;
    o.filter = TransformFilter::Box;
    const DeepImage moved = transform(image, Affine2D::translate(1.0 / 16, 0), o);
    ASSERT_EQ(moved.dataWindow(), box(0, 0, 1, 0));
    const Flags half = withPartialCount(kFlagHardSurface | kFlagAdditive, 128);
    EXPECT_EQ(masksAt(moved, 0, 0),
              (Frags{{kMaskFull & ~kColumn0, kFlagHardSurface}, {kColumn0, half}}));
    EXPECT_EQ(masksAt(moved, 1, 0), (Frags{{kColumn0, half}}));
    const FlatImage f = flat(moved);
    EXPECT_FLOAT_EQ(f.at(f.findChannel("A"), 0, 0), 7.5f / 8);
    EXPECT_FLOAT_EQ(f.at(f.findChannel("A"), 1, 0), 0.5f / 8);
    EXPECT_FLOAT_EQ(f.at(f.findChannel("R"), 0, 0), 7.5f / 8);
    // Channels and depth are untouched; only masks and flags change.
    for (std::size_t k = 0; k < moved.sampleCount(); ++k) EXPECT_EQ(moved.channelData(3)[k], 1.0f);
}

TEST(Transform, BoxFragmentsOfOneSurfaceSumBackToOpaque) {
    // Three opaque pixels at one depth: after 1/16, the middle pixel's left column is covered
    // half by each neighbour; the additive fragments sum to alpha 1 there.
    const DeepImage image =
        makeImage(3, 1, {{{1, 1, 1, 0, 0, 1}}, {{1, 1, 0, 1, 0, 1}}, {{1, 1, 0, 0, 1, 1}}});
    TransformOptions o;
    o.filter = TransformFilter::Box;
    const FlatImage f = flat(transform(image, Affine2D::translate(1.0 / 16, 0), o));
    EXPECT_FLOAT_EQ(f.at(f.findChannel("A"), 1, 0), 1.0f);
    EXPECT_NEAR(f.at(f.findChannel("R"), 1, 0), 0.5 / 8, 1e-7);
    EXPECT_NEAR(f.at(f.findChannel("G"), 1, 0), 7.5 / 8, 1e-7);
    // At different depths, the fragments occlude each other (the documented limit of the model).
    const DeepImage steps =
        makeImage(3, 1, {{{1, 1, 1, 0, 0, 1}}, {{2, 2, 0, 1, 0, 1}}, {{3, 3, 0, 0, 1, 1}}});
    const FlatImage g = flat(transform(steps, Affine2D::translate(1.0 / 16, 0), o));
    EXPECT_NEAR(g.at(g.findChannel("A"), 1, 0), (7 + 0.75) / 8, 1e-6);
}

TEST(Transform, BoxWeightsOfPartialSamplesMultiply) {
    const Flags quarter = withPartialCount(kFlagAdditive, 64);
    const DeepImage image = makePixel({{1, 1, 1, 0, 0, 1, kMaskFull, quarter}});
    TransformOptions o;
    o.filter = TransformFilter::Box;
    const DeepImage moved = transform(image, Affine2D::translate(1.0 / 16, 0), o);
    EXPECT_EQ(masksAt(moved, 1, 0), (Frags{{kColumn0, withPartialCount(kFlagAdditive, 32)}}));
    EXPECT_EQ(masksAt(moved, 0, 0), (Frags{{kMaskFull & ~kColumn0, quarter},
                                           {kColumn0, withPartialCount(kFlagAdditive, 32)}}));
}

TEST(Transform, BoxAndNearestAgreeOnSubpixelExactTransforms) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 7, 5), rgbaId(), 9);
    TransformOptions box4;
    box4.filter = TransformFilter::Box;
    for (const Affine2D& m : {Affine2D::translate(0.625, -0.25), Affine2D::rotate(270, 4, 3),
                              Affine2D::scale(-1, 1, 4, 0)})
        EXPECT_EQ(deeptest::bitDifference(transform(image, m, box4), transform(image, m)), "");
}

TEST(Transform, SameBitsForAnyThreadCount) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 40, 30), rgbaId(), 5);
    for (TransformFilter f : {TransformFilter::Nearest, TransformFilter::Box}) {
        TransformOptions one, two;
        one.filter = two.filter = f;
        one.threads = 1;
        two.threads = 2;
        const Affine2D m = Affine2D::rotate(33, 20, 15).after(Affine2D::scale(1.3, 0.8, 0, 0));
        EXPECT_EQ(deeptest::bitDifference(transform(image, m, one), transform(image, m, two)), "");
    }
}

TEST(Transform, RotationKeepsTheFlattenedTotalAndDepths) {
    // A rotation point-samples coverage: the flattened sum of an opaque disc-like blob stays
    // close to the original (subpixel error only), and every output depth is an input depth.
    const DeepImage image = deeptest::randomImage(box(0, 0, 31, 31), rgbaId(), 12, 3);
    const DeepImage r = transform(image, Affine2D::rotate(17, 16, 16));
    for (std::size_t k = 0; k < r.sampleCount(); ++k)
        EXPECT_TRUE(r.zFront()[k] >= 1.0f && r.zFront()[k] <= 4.5f);
    const double before = planeSum(flat(image), "A"), after = planeSum(flat(r), "A");
    EXPECT_NEAR(after / before, 1.0, 0.02);
}

TEST(Transform, ExtremeScalesStayInRange) {
    const DeepImage image = deeptest::randomImage(box(0, 0, 15, 15), rgbaId(), 6);
    // Everything lands in one output pixel; its points see a few input subpixels.
    const DeepImage tiny = transform(image, Affine2D::scale(1e-7, 1e-7, 0, 0));
    EXPECT_EQ(tiny.dataWindow(), box(0, 0, 0, 0));
    EXPECT_LE(tiny.sampleCount(), image.sampleCount());
    // Far away: the output window moves, the samples come along.
    const DeepImage far = transform(image, Affine2D::translate(1e8, -1e8));
    EXPECT_EQ(far.sampleCount(), image.sampleCount());
    EXPECT_THROW(transform(image, Affine2D::translate(1e12, 0)), Error);
}

TEST(Transform, EmptyImageAndBadOptions) {
    DeepImage empty(Box2i(), {deeptest::channel("A")});
    EXPECT_EQ(transform(empty, Affine2D::translate(1, 1)).pixelCount(), 0u);
    TransformOptions o;
    o.filter = TransformFilter::Box;
    o.boxPoints = 3;
    EXPECT_THROW(transform(makePixel({{}}), Affine2D(), o), Error);
    o.boxPoints = 4;
    o.maxPixels = 100;
    EXPECT_THROW(transform(makePixel({{}}), Affine2D::scale(20, 20, 0, 0), o), Error);
    EXPECT_EQ(parseTransformFilter("box"), TransformFilter::Box);
    EXPECT_THROW(parseTransformFilter("bilinear"), Error);
}
