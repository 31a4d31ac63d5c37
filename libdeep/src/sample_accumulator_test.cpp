// TileAccumulator: the paper's collapsing cases on hand-made pixels, the keys one by one, the
// sample limit, order independence and the assembly of an image from tiles.
#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>
#include <deep/sample_accumulator.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

using namespace deep;

namespace {

const Box2i kPixel({0, 0}, {0, 0});

struct H { // a hit with its values, for building test pixels
    Mask mask;
    float zf, zb, a, r, g, b;
    Flags flags = kFlagHardSurface;
    std::optional<std::uint32_t> id;
    std::optional<std::array<float, 3>> normal;
};

CollapseOptions keysOff() {
    CollapseOptions o;
    o.depthTolerance.reset();
    o.colorTolerance.reset();
    o.alphaTolerance.reset();
    return o;
}

CollapsedTile collapseHits(const std::vector<H>& hits, const CollapseOptions& o,
                           CollapseStats* stats = nullptr) {
    TileAccumulator acc(kPixel, 3, o);
    for (const H& h : hits) {
        const float values[3] = {h.r, h.g, h.b};
        Hit hit;
        hit.mask = h.mask;
        hit.zFront = h.zf;
        hit.zBack = h.zb;
        hit.alpha = h.a;
        hit.values = values;
        hit.flags = h.flags;
        hit.id = h.id;
        hit.normal = h.normal;
        acc.addHit(0, 0, hit);
    }
    CollapsedTile t;
    acc.collapse(t);
    if (stats) *stats = acc.stats();
    return t;
}

// One-pixel images of the hits and of the collapsed tile, to compare their flattens.
DeepImage imageOf(const std::vector<H>& hits) {
    DeepImage img(kPixel, {{"R", ChannelType::Float},
                           {"G", ChannelType::Float},
                           {"B", ChannelType::Float},
                           {"A", ChannelType::Float}});
    img.setSampleCounts(std::vector<std::uint32_t>{std::uint32_t(hits.size())});
    for (std::size_t i = 0; i < hits.size(); ++i) {
        img.zFront()[i] = hits[i].zf;
        img.zBack()[i] = hits[i].zb;
        img.masks()[i] = hits[i].mask;
        img.flags()[i] = hits[i].flags;
        img.channelData(0)[i] = hits[i].r;
        img.channelData(1)[i] = hits[i].g;
        img.channelData(2)[i] = hits[i].b;
        img.channelData(3)[i] = hits[i].a;
    }
    img.setHasMasks(true);
    return img;
}

DeepImage imageOf(const CollapsedTile& t) {
    std::vector<Channel> ch{{"R", ChannelType::Float},
                            {"G", ChannelType::Float},
                            {"B", ChannelType::Float},
                            {"A", ChannelType::Float}};
    SampleLayout layout;
    layout.valueChannels = {0, 1, 2};
    layout.alphaChannel = 3;
    return assembleDeepImage(t.tile(), ch, layout, {&t});
}

std::vector<H> opaqueSurface(float z, float r, float g, float b, Mask mask = kMaskFull) {
    std::vector<H> hits;
    for (int k = 0; k < 64; ++k)
        if ((mask >> k) & 1u) hits.push_back({Mask(1) << k, z, z, 1.0f, r, g, b});
    return hits;
}

std::vector<H> operator+(std::vector<H> a, const std::vector<H>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

} // namespace

TEST(TileAccumulator, SixtyFourCoplanarHitsBecomeOneSampleWithAFullMask) {
    const CollapsedTile t =
        collapseHits(opaqueSurface(2.0f, 0.25f, 0.5f, 0.125f), CollapseOptions{});
    ASSERT_EQ(t.sampleCount(), 1u);
    EXPECT_EQ(t.masks()[0], kMaskFull);
    EXPECT_EQ(t.zFront()[0], 2.0f);
    EXPECT_EQ(t.zBack()[0], 2.0f);
    EXPECT_EQ(t.flags()[0], kFlagHardSurface);
    EXPECT_EQ(t.alpha()[0], 1.0f);
    EXPECT_EQ(t.values()[0], 0.25f);
    EXPECT_EQ(t.values()[1], 0.5f);
    EXPECT_EQ(t.values()[2], 0.125f);
}

TEST(TileAccumulator, TiltedTexturedSurfaceCollapsesWithinTheDepthTolerance) {
    std::vector<H> hits;
    double mean = 0.0;
    for (int k = 0; k < 64; ++k) {
        const float z = 2.0f + 0.001f * float(k), r = 0.5f + 0.005f * float(k % 8);
        hits.push_back({Mask(1) << k, z, z, 1.0f, r, 0.5f, 0.5f});
        mean += r / 64.0;
    }
    // Exact: 64 different depths stay 64 samples.
    EXPECT_EQ(collapseHits(hits, CollapseOptions{}).sampleCount(), 64u);
    CollapseOptions o;
    o.depthTolerance = 0.1f;
    o.colorTolerance.reset(); // colour is averaged (the texture varies)
    const CollapsedTile t = collapseHits(hits, o);
    ASSERT_EQ(t.sampleCount(), 1u);
    EXPECT_EQ(t.masks()[0], kMaskFull);
    EXPECT_EQ(t.zFront()[0], 2.0f);
    EXPECT_EQ(t.zBack()[0], 2.0f + 0.001f * 63.0f);
    EXPECT_EQ(t.alpha()[0], 1.0f);
    EXPECT_NEAR(t.values()[0], mean, 1e-7);
    // An opaque front surface: the box-filtered pixel is unchanged by averaging its colour.
    EXPECT_LT(flattenDifference(imageOf(hits), imageOf(t)).max, 1e-6);
    // A tolerance smaller than the spread splits it (complete linkage on Z).
    o.depthTolerance = 0.0305f;
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 3u);
}

TEST(TileAccumulator, TwoSurfacesOfDifferentIdsStayTwo) {
    std::vector<H> a = opaqueSurface(1.0f, 1, 0, 0, kMaskLeftHalf),
                   b = opaqueSurface(1.0f, 1, 0, 0, kMaskRightHalf);
    for (H& h : a) h.id = 1;
    for (H& h : b) h.id = 2;
    CollapseOptions o = keysOff();
    EXPECT_EQ(collapseHits(a + b, o).sampleCount(), 1u); // nothing tells them apart
    o.byId = true;
    const CollapsedTile t = collapseHits(a + b, o);
    ASSERT_EQ(t.sampleCount(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
        ASSERT_TRUE(t.hasId(k));
        EXPECT_EQ(t.masks()[k], t.ids()[k] == 1 ? kMaskLeftHalf : kMaskRightHalf);
    }
}

TEST(TileAccumulator, ASurfaceSeenThroughAVolumeKeepsTheVolumeSeparate) {
    std::vector<H> hits = opaqueSurface(5.0f, 0, 0, 1);
    for (int k = 0; k < 64; ++k)
        hits.push_back({Mask(1) << k, 1.0f, 2.0f, 0.3f, 0.3f, 0.3f, 0.3f, kFlagsNone});
    const CollapsedTile t = collapseHits(hits, keysOff()); // no key at all: still two
    ASSERT_EQ(t.sampleCount(), 2u);
    EXPECT_EQ(t.flags()[0], kFlagsNone);
    EXPECT_EQ(t.zFront()[0], 1.0f);
    EXPECT_EQ(t.zBack()[0], 2.0f);
    EXPECT_EQ(t.flags()[1], kFlagHardSurface);
    EXPECT_EQ(t.masks()[0], kMaskFull);
    EXPECT_EQ(t.masks()[1], kMaskFull);
    EXPECT_LT(flattenDifference(imageOf(hits), imageOf(t)).max, 1e-6);
}

TEST(TileAccumulator, SeveralHitsOfAClusterInOneSubpixelCompositeFrontToBack) {
    // Two layers of one transparent surface, 0.01 apart, in every subpixel; one clusters them.
    std::vector<H> hits;
    for (int k = 0; k < 64; ++k) {
        hits.push_back({Mask(1) << k, 1.0f, 1.0f, 0.5f, 0.5f, 0, 0});
        hits.push_back({Mask(1) << k, 1.01f, 1.01f, 0.5f, 0, 0.5f, 0});
    }
    CollapseOptions o;
    o.depthTolerance = 0.1f;
    const CollapsedTile t = collapseHits(hits, o);
    ASSERT_EQ(t.sampleCount(), 1u);
    EXPECT_FLOAT_EQ(t.alpha()[0], 0.75f); // 0.5 over 0.5
    EXPECT_FLOAT_EQ(t.values()[0], 0.5f);
    EXPECT_FLOAT_EQ(t.values()[1], 0.25f);
    EXPECT_LT(flattenDifference(imageOf(hits), imageOf(t)).max, 1e-6);
}

TEST(TileAccumulator, CoincidentOpaqueHitsOfAClusterStayApart) {
    // Two identical opaque red hits in every subpixel and an opaque blue one of another object,
    // all at one depth: the kernel shares coincident opaque samples equally (1/3 each), so
    // combining the two reds into one sample would give red 1/2. They must stay two.
    std::vector<H> hits;
    for (int k = 0; k < 64; ++k) {
        for (int copy = 0; copy < 2; ++copy)
            hits.push_back({Mask(1) << k, 1, 1, 1, 1, 0, 0, kFlagHardSurface, 1});
        hits.push_back({Mask(1) << k, 1, 1, 1, 0, 0, 1, kFlagHardSurface, 2});
    }
    CollapseOptions o;
    o.byId = true;
    const CollapsedTile t = collapseHits(hits, o);
    EXPECT_EQ(t.sampleCount(), 3u);
    EXPECT_LT(flattenDifference(imageOf(hits), imageOf(t)).max, 1e-6);
    const FlatImage f = flatten(imageOf(t));
    EXPECT_NEAR(f.at(f.findChannel("R"), 0, 0), 2.0 / 3.0, 1e-6);
}

TEST(TileAccumulator, LayeringKeepsASurfaceApartWhereAnotherCutsThroughIt) {
    // A red surface tilted from depth 1.0 (left) to 1.2 (right); a blue one at 1.1 on the left
    // half, behind the red there. Without the layering rule the red cluster would span
    // [1.0, 1.2] over the blue and let half of it through.
    std::vector<H> hits;
    for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
            const float z = 1.0f + 0.2f * float(sx) / 7.0f;
            hits.push_back({subpixelBit(sx, sy), z, z, 1.0f, 1, 0, 0, kFlagHardSurface, 1});
            if (sx < 4)
                hits.push_back(
                    {subpixelBit(sx, sy), 1.1f, 1.1f, 1.0f, 0, 0, 1, kFlagHardSurface, 2});
        }
    CollapseOptions o = keysOff();
    o.byId = true;
    const CollapsedTile t = collapseHits(hits, o);
    EXPECT_EQ(t.sampleCount(), 3u);
    const DeepImage out = imageOf(t);
    EXPECT_LT(flattenDifference(imageOf(hits), out).max, 1e-6);
    const FlatImage f = flatten(out);
    EXPECT_NEAR(f.at(f.findChannel("R"), 0, 0), 1.0, 1e-6);
    EXPECT_NEAR(f.at(f.findChannel("B"), 0, 0), 0.0, 1e-6);
}

TEST(TileAccumulator, TheResultDoesNotDependOnTheOrderOfTheHits) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<H> hits;
    for (int i = 0; i < 300; ++i) {
        const float z = float(int(u(rng) * 20)) * 0.05f + 1.0f, a = u(rng);
        hits.push_back({Mask(1) << int(u(rng) * 63.99f), z, z + (i % 3 == 0 ? 0.2f : 0.0f), a,
                        a * u(rng), a * u(rng), a * u(rng),
                        i % 3 == 0 ? kFlagsNone : kFlagHardSurface, std::uint32_t(i % 4)});
    }
    CollapseOptions o;
    o.depthTolerance = 0.12f;
    o.colorTolerance = 0.3f;
    o.alphaTolerance = 0.3f;
    o.byId = true;
    o.maxSamples = 6;
    const CollapsedTile ref = collapseHits(hits, o);
    EXPECT_LE(ref.sampleCount(), 6u + 0u);
    for (int trial = 0; trial < 3; ++trial) {
        std::shuffle(hits.begin(), hits.end(), rng);
        const CollapsedTile t = collapseHits(hits, o);
        ASSERT_EQ(t.sampleCount(), ref.sampleCount());
        const std::size_t n = t.sampleCount();
        EXPECT_EQ(std::memcmp(t.zFront(), ref.zFront(), n * 4), 0);
        EXPECT_EQ(std::memcmp(t.zBack(), ref.zBack(), n * 4), 0);
        EXPECT_EQ(std::memcmp(t.masks(), ref.masks(), n * 8), 0);
        EXPECT_EQ(std::memcmp(t.alpha(), ref.alpha(), n * 4), 0);
        EXPECT_EQ(std::memcmp(t.values(), ref.values(), n * 12), 0);
        EXPECT_EQ(std::memcmp(t.ids(), ref.ids(), n * 4), 0);
    }
}

TEST(TileAccumulator, TheLimitMergesThePairThatChangesThePixelLeast) {
    // Red left and right halves of two objects at one depth, and a green background: merging the
    // halves changes nothing; merging either with the background would.
    std::vector<H> a = opaqueSurface(1.0f, 1, 0, 0, kMaskLeftHalf),
                   b = opaqueSurface(1.0f, 1, 0, 0, kMaskRightHalf),
                   c = opaqueSurface(3.0f, 0, 1, 0);
    for (H& h : a) h.id = 1;
    for (H& h : b) h.id = 2;
    for (H& h : c) h.id = 3;
    CollapseOptions o;
    o.byId = true;
    o.maxSamples = 2;
    CollapseStats stats;
    const CollapsedTile t = collapseHits(a + b + c, o, &stats);
    ASSERT_EQ(t.sampleCount(), 2u);
    EXPECT_EQ(t.masks()[0], kMaskFull);
    EXPECT_EQ(t.zFront()[0], 1.0f);
    EXPECT_EQ(t.values()[0], 1.0f);
    EXPECT_EQ(stats.limitMerges, 1u);
    EXPECT_EQ(stats.maxMergeCost, 0.0);
}

TEST(TileAccumulator, TheMeasuredCostIsTheFlattenedChange) {
    // A transparent red left half at depth 1, an opaque blue surface at 3 and between them a
    // half-transparent matte, which never merges: with K = 1 red and blue must merge around the
    // matte, and the flattened pixel changes by exactly the measured cost. (With nothing else
    // in the pixel, merging everything into one sample would cost nothing.)
    std::vector<H> hits = opaqueSurface(3.0f, 0, 0, 1);
    for (int k = 0; k < 64; ++k) {
        hits.push_back({Mask(1) << k, 2, 2, 0.5f, 0, 0, 0, kFlagHardSurface | kFlagMatte});
        if ((kMaskLeftHalf >> k) & 1u) hits.push_back({Mask(1) << k, 1, 1, 0.5f, 0.5f, 0, 0});
    }
    CollapseOptions o;
    o.maxSamples = 1;
    CollapseStats stats;
    const CollapsedTile t = collapseHits(hits, o, &stats);
    ASSERT_EQ(t.sampleCount(), 2u);
    EXPECT_EQ(stats.pixelsOverLimit, 1u);
    const double error = flattenDifference(imageOf(hits), imageOf(t)).max;
    EXPECT_GT(error, 0.01);
    EXPECT_NEAR(error, stats.maxMergeCost, 1e-6);
}

TEST(TileAccumulator, OnlyTheLimitMergesVolumeWithSurfaceAndMattesNever) {
    std::vector<H> hits = opaqueSurface(5.0f, 0, 0, 1);
    for (int k = 0; k < 64; ++k)
        hits.push_back({Mask(1) << k, 1.0f, 2.0f, 0.3f, 0.3f, 0.3f, 0.3f, kFlagsNone});
    CollapseOptions o = keysOff();
    o.maxSamples = 2;
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 2u);
    o.maxSamples = 1;
    CollapseStats stats;
    const CollapsedTile one = collapseHits(hits, o, &stats);
    ASSERT_EQ(one.sampleCount(), 1u);
    EXPECT_EQ(one.zFront()[0], 1.0f);
    EXPECT_EQ(one.zBack()[0], 5.0f);
    EXPECT_NEAR(flattenDifference(imageOf(hits), imageOf(one)).max, stats.maxMergeCost, 1e-6);
    // A matte surface and a non-matte one never merge, whatever K.
    std::vector<H> matte = opaqueSurface(5.0f, 0, 0, 0);
    for (H& h : matte) h.flags = kFlagHardSurface | kFlagMatte;
    const CollapsedTile two =
        collapseHits(matte + opaqueSurface(1.0f, 1, 0, 0, kMaskLeftHalf), o, &stats);
    EXPECT_EQ(two.sampleCount(), 2u);
    EXPECT_EQ(stats.pixelsOverLimit, 1u);
}

TEST(TileAccumulator, NormalKey) {
    std::vector<H> hits;
    for (int k = 0; k < 64; ++k) {
        const std::array<float, 3> n =
            k < 32 ? std::array<float, 3>{0, 0, 2} : std::array<float, 3>{0, 1, 1};
        hits.push_back({Mask(1) << k, 1, 1, 1, 1, 1, 1, kFlagHardSurface, {}, n});
    }
    CollapseOptions o = keysOff();
    o.normalTolerance = 40.0f; // the normals are 45 degrees apart
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 2u);
    o.normalTolerance = 50.0f;
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 1u);
    hits[0].normal.reset(); // no normal: agrees only with hits without one
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 2u);
}

TEST(TileAccumulator, RelativeDepthTolerance) {
    std::vector<H> hits = opaqueSurface(100.0f, 1, 0, 0, kMaskLeftHalf) +
                          opaqueSurface(100.5f, 1, 0, 0, kMaskRightHalf);
    CollapseOptions o;
    o.depthTolerance = 0.1f;
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 2u);
    o.depthRelative = true;
    o.depthTolerance = 0.01f; // 1 at depth 100
    EXPECT_EQ(collapseHits(hits, o).sampleCount(), 1u);
}

TEST(TileAccumulator, AlphaToleranceSplitsByTheSubpixelComposites) {
    std::vector<H> hits;
    for (int k = 0; k < 64; ++k) {
        const float a = (kMaskLeftHalf >> k) & 1u ? 0.5f : 0.9f;
        hits.push_back({Mask(1) << k, 1, 1, a, a, a, a});
    }
    CollapseOptions o;
    o.colorTolerance.reset();
    o.alphaTolerance = 0.3f;
    const CollapsedTile split = collapseHits(hits, o);
    ASSERT_EQ(split.sampleCount(), 2u);
    EXPECT_EQ(split.masks()[0] | split.masks()[1], kMaskFull);
    EXPECT_TRUE(split.masks()[0] == kMaskLeftHalf || split.masks()[0] == kMaskRightHalf);
    o.alphaTolerance = 0.4f;
    const CollapsedTile one = collapseHits(hits, o);
    ASSERT_EQ(one.sampleCount(), 1u);
    EXPECT_FLOAT_EQ(one.alpha()[0], 0.7f);
}

TEST(TileAccumulator, TilesAssembleIntoAnImage) {
    const Box2i window({10, 20}, {13, 21});
    CollapseOptions o;
    TileAccumulator acc(Box2i({10, 20}, {11, 21}), 2, o);
    std::vector<CollapsedTile> tiles(2);
    for (int t = 0; t < 2; ++t) {
        if (t == 1) acc.reset(Box2i({12, 20}, {13, 21}));
        for (int y = 20; y <= 21; ++y)
            for (int x = acc.tile().min.x; x <= acc.tile().max.x; ++x)
                for (int k = 0; k < 64; ++k) {
                    const float v[2] = {0.25f, float(x)};
                    Hit h;
                    h.mask = Mask(1) << k;
                    h.zFront = h.zBack = float(y);
                    h.alpha = 0.5f;
                    h.values = v;
                    h.id = std::uint32_t(x * 100 + y);
                    acc.addHit(x, y, h);
                }
        acc.collapse(tiles[std::size_t(t)]);
        EXPECT_EQ(acc.hitCount(), 0u);
    }
    EXPECT_EQ(acc.stats().inputSamples, 8u * 64u);
    EXPECT_EQ(acc.stats().outputSamples, 8u);
    std::vector<Channel> ch{{"R", ChannelType::Half},
                            {"X", ChannelType::Float},
                            {"A", ChannelType::Half},
                            {"id", ChannelType::Uint}};
    SampleLayout layout;
    layout.valueChannels = {0, 1};
    layout.alphaChannel = 2;
    layout.idChannel = 3;
    const DeepImage img = assembleDeepImage(window, ch, layout, {&tiles[0], &tiles[1]});
    for (int y = 20; y <= 21; ++y)
        for (int x = 10; x <= 13; ++x) {
            const SampleRange r = img.samples(x, y);
            ASSERT_EQ(r.count, 1u);
            EXPECT_EQ(img.zFront()[r.begin], float(y));
            EXPECT_EQ(img.masks()[r.begin], kMaskFull);
            EXPECT_EQ(img.channelData(0)[r.begin], 0.25f);
            EXPECT_EQ(img.channelData(1)[r.begin], float(x));
            EXPECT_EQ(img.channelData(2)[r.begin], 0.5f);
            EXPECT_EQ(img.uintData(3)[r.begin], std::uint32_t(x * 100 + y));
        }
    EXPECT_THROW(assembleDeepImage(window, ch, layout, {&tiles[0], &tiles[0]}), Error);
}

TEST(TileAccumulator, ReusedAccumulatorsGiveTheSameResult) {
    const Box2i a({0, 0}, {3, 3}), b({4, 0}, {7, 3});
    auto fill = [](TileAccumulator& acc, std::uint32_t seed) {
        std::mt19937 rng(seed);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        for (int i = 0; i < 2000; ++i) {
            const float v[1] = {u(rng) * 0.5f}, z = 1.0f + float(int(u(rng) * 5)) * 0.1f;
            Hit h;
            h.mask = Mask(1) << int(u(rng) * 63.99f);
            h.zFront = h.zBack = z;
            h.alpha = 0.5f;
            h.values = v;
            acc.addHit(acc.tile().min.x + int(u(rng) * 3.99f), int(u(rng) * 3.99f), h);
        }
    };
    CollapseOptions o;
    o.depthTolerance = 0.05f;
    o.colorTolerance.reset();
    o.maxSamples = 3;
    TileAccumulator reused(a, 1, o), fresh(b, 1, o);
    CollapsedTile first, second, ref;
    fill(reused, 1);
    reused.collapse(first);
    reused.reset(b);
    fill(reused, 2);
    reused.collapse(second);
    fill(fresh, 2);
    fresh.collapse(ref);
    ASSERT_EQ(second.sampleCount(), ref.sampleCount());
    EXPECT_EQ(std::memcmp(second.values(), ref.values(), ref.sampleCount() * 4), 0);
    EXPECT_EQ(std::memcmp(second.masks(), ref.masks(), ref.sampleCount() * 8), 0);
    for (int y = 0; y < 4; ++y)
        for (int x = 4; x < 8; ++x) EXPECT_LE(second.sampleCount(x, y), 3u);
}

TEST(TileAccumulator, RefusesHitsOutsideItsTile) {
    TileAccumulator acc(Box2i({0, 0}, {7, 7}), 0);
    Hit h;
    EXPECT_THROW(acc.addHit(8, 0, h), Error);
    EXPECT_NO_THROW(acc.addHit(7, 7, h));
    TileAccumulator withValues(Box2i({0, 0}, {7, 7}), 3);
    EXPECT_THROW(withValues.addHit(0, 0, h), Error); // no values given
}

TEST(TileAccumulator, PixelByPixelGivesTheBufferedResult) {
    // A 5 x 3 tile (two pixels left empty), random hits added pixel by pixel in row order to a
    // PixelByPixel accumulator and in the same order to a buffered one: the same bits (samples
    // of equal depth keep the order of their first hits, so the order of the calls is kept);
    // twice on one accumulator to cover the swapped buffers.
    const Box2i tile({2, 1}, {6, 3});
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    struct PixelHit {
        int x, y;
        H h;
    };
    CollapseOptions o;
    o.depthTolerance = 0.05f;
    o.byId = true;
    TileAccumulator streamed(tile, 3, o);
    std::uint64_t streamedHits = 0;
    for (int round = 0; round < 2; ++round) {
        std::vector<PixelHit> hits;
        for (int y = tile.min.y; y <= tile.max.y; ++y)
            for (int x = tile.min.x; x <= tile.max.x; ++x) {
                if ((x == 3 && y == 1) || (x == 6 && y == 3)) continue;
                const int n = 1 + int(u(rng) * 40);
                for (int i = 0; i < n; ++i) {
                    const float z = 1.0f + float(int(u(rng) * 6)) * 0.04f, a = u(rng);
                    hits.push_back({x,
                                    y,
                                    {Mask(1) << int(u(rng) * 63.99f), z, z, a, a * u(rng),
                                     a * u(rng), a * u(rng), kFlagHardSurface, std::uint32_t(i % 2),
                                     std::array<float, 3>{0, 0, 1}}});
                }
            }
        auto add = [](TileAccumulator& acc, const PixelHit& p) {
            const float values[3] = {p.h.r, p.h.g, p.h.b};
            Hit hit;
            hit.mask = p.h.mask;
            hit.zFront = p.h.zf;
            hit.zBack = p.h.zb;
            hit.alpha = p.h.a;
            hit.values = values;
            hit.flags = p.h.flags;
            hit.id = p.h.id;
            hit.normal = p.h.normal;
            acc.addHit(p.x, p.y, hit);
        };
        streamed.reset(tile, HitOrder::PixelByPixel);
        for (const PixelHit& p : hits) add(streamed, p);
        EXPECT_EQ(streamed.hitCount(), hits.size());
        CollapsedTile s, b;
        streamed.collapse(s);
        TileAccumulator buffered(tile, 3, o);
        for (const PixelHit& p : hits) add(buffered, p);
        buffered.collapse(b);
        ASSERT_EQ(s.sampleCount(), b.sampleCount());
        ASSERT_GT(s.sampleCount(), 13u);
        EXPECT_EQ(s.tile(), b.tile());
        for (int y = tile.min.y; y <= tile.max.y; ++y)
            for (int x = tile.min.x; x <= tile.max.x; ++x)
                EXPECT_EQ(s.sampleCount(x, y), b.sampleCount(x, y)) << x << "," << y;
        EXPECT_EQ(s.sampleCount(3, 1), 0u);
        const std::size_t n = s.sampleCount();
        EXPECT_EQ(std::memcmp(s.zFront(), b.zFront(), n * 4), 0);
        EXPECT_EQ(std::memcmp(s.masks(), b.masks(), n * 8), 0);
        EXPECT_EQ(std::memcmp(s.alpha(), b.alpha(), n * 4), 0);
        EXPECT_EQ(std::memcmp(s.values(), b.values(), n * 12), 0);
        EXPECT_EQ(std::memcmp(s.ids(), b.ids(), n * 4), 0);
        streamedHits += hits.size();
        EXPECT_EQ(streamed.stats().inputSamples, streamedHits);
        EXPECT_EQ(buffered.stats().inputSamples, hits.size());
    }
}

TEST(TileAccumulator, PixelByPixelRefusesAnEarlierPixel) {
    TileAccumulator acc(Box2i({0, 0}, {3, 3}), 0);
    acc.reset(Box2i({0, 0}, {3, 3}), HitOrder::PixelByPixel);
    Hit h;
    h.mask = 1;
    h.zFront = h.zBack = 1.0f;
    h.alpha = 0.5f;
    EXPECT_NO_THROW(acc.addHit(1, 1, h));
    EXPECT_NO_THROW(acc.addHit(1, 1, h));
    EXPECT_NO_THROW(acc.addHit(2, 1, h));
    EXPECT_THROW(acc.addHit(1, 1, h), Error);
    EXPECT_THROW(acc.addHit(3, 0, h), Error);
    CollapsedTile t;
    acc.collapse(t);
    EXPECT_EQ(t.sampleCount(1, 1), 1u);
    EXPECT_EQ(t.sampleCount(2, 1), 1u);
    EXPECT_EQ(t.sampleCount(3, 0), 0u);
}
