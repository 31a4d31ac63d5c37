// Hits in any pixel order (the micropolygon mode's): the buckets hand them on pixel by pixel, and
// TileSamples, which then folds them into pre-clusters, gives the tile the accumulator gives
// the same hits in that order, bit for bit.
#include "pixel_hit_buckets.h"
#include "tile_samples.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

namespace render {
namespace {

const deep::Box2i kTile(Imath::V2i(10, 20), Imath::V2i(13, 22)); // 4 x 3, not at the origin

TEST(PixelHitBuckets, HandsHitsOnInRowOrderEachPixelsInArrivalOrder) {
    PixelHitBuckets b;
    b.start(kTile, 2);
    struct In {
        int x, y;
        float z;
    };
    const std::vector<In> in = {{13, 22, 1}, {10, 20, 2}, {13, 22, 3}, {11, 20, 4},
                                {10, 21, 5}, {10, 20, 6}, {12, 22, 7}};
    for (const In& i : in) {
        const float values[2] = {i.z * 10, i.z * 100};
        deep::Hit h;
        h.mask = deep::Mask(1) << int(i.z);
        h.zFront = i.z;
        h.zBack = i.z + 0.5f;
        h.alpha = i.z / 10;
        h.values = values;
        h.flags = i.z == 5 ? deep::kFlagsNone : deep::kFlagHardSurface;
        if (i.z != 4) h.id = std::uint32_t(i.z) + 7;
        if (i.z == 3) h.normal = std::array<float, 3>{0.25f, -1.0f, 2.0f};
        b.add(i.x, i.y, h);
    }
    EXPECT_EQ(b.size(), in.size());
    std::vector<float> order;
    b.drain([&](int x, int y, const deep::Hit& h) {
        const auto it =
            std::find_if(in.begin(), in.end(), [&](const In& i) { return i.z == h.zFront; });
        ASSERT_NE(it, in.end());
        EXPECT_EQ(x, it->x);
        EXPECT_EQ(y, it->y);
        EXPECT_EQ(h.mask, deep::Mask(1) << int(h.zFront));
        EXPECT_EQ(h.zBack, h.zFront + 0.5f);
        EXPECT_EQ(h.alpha, h.zFront / 10);
        EXPECT_EQ(h.values[0], h.zFront * 10);
        EXPECT_EQ(h.values[1], h.zFront * 100);
        EXPECT_EQ(h.flags, h.zFront == 5 ? deep::kFlagsNone : deep::kFlagHardSurface);
        EXPECT_EQ(h.id.has_value(), h.zFront != 4);
        if (h.id) EXPECT_EQ(*h.id, std::uint32_t(h.zFront) + 7);
        EXPECT_EQ(h.normal.has_value(), h.zFront == 3);
        if (h.normal) EXPECT_EQ((*h.normal)[2], 2.0f);
        order.push_back(h.zFront);
    });
    // (10,20): 2 then 6; (11,20): 4; (10,21): 5; (12,22): 7; (13,22): 1 then 3.
    EXPECT_EQ(order, (std::vector<float>{2, 6, 4, 5, 7, 1, 3}));
    EXPECT_EQ(b.size(), 0u);
    EXPECT_THROW(b.add(14, 20, deep::Hit{}), std::logic_error);
}

// A scene of four objects (one a matte) and a medium, just enough for TileSamples.
Scene fourObjects() {
    Scene s;
    for (std::uint32_t i = 0; i < 4; ++i) {
        Object o;
        o.id = i + 1;
        o.matte = i == 3;
        s.objects.push_back(o);
    }
    Medium m;
    s.media.push_back(m);
    return s;
}

struct Added {
    SampleSite at;
    int object; // -1: a volume segment
    SurfaceSample s;
    VolumeSegment v;
    float values[3];
};

// Every subpixel of every pixel of the tile sees a plane of object 0 (tilted within or beyond the
// depth tolerance), its back face, in some pixels a second object crossing it, a matte or a
// volume segment; shuffled, as micropolygons scatter their hits over a tile. No two samples out
// share a depth exactly: the collapse orders such a tie by its hits' arrival, which the folding
// changes (in the ray mode as well).
std::vector<Added> scattered(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.05f, 1.0f);
    std::vector<Added> out;
    int p = 0;
    for (int y = kTile.min.y; y <= kTile.max.y; ++y)
        for (int x = kTile.min.x; x <= kTile.max.x; ++x, ++p)
            for (int k = 0; k < 64; ++k) {
                auto surface = [&](int object, float z, float alpha) {
                    Added a{};
                    a.at = {x, y, deep::Mask(1) << k};
                    a.object = object;
                    a.s.depth = z;
                    a.s.alpha = alpha;
                    a.s.normal = glm::vec3(0, 0, 1);
                    for (float& v : a.values) v = u(rng);
                    out.push_back(a);
                };
                const float t = float(k) / 63.0f;
                surface(0, 5.0f + (p % 3 == 1 ? 0.3f : 0.02f) * t, 1.0f);
                surface(0, 9.0f + 0.03f * t, 1.0f);
                if (p % 4 == 2) surface(1, 5.01f + 0.01f * u(rng), 0.5f);
                if (p % 5 == 3 && k % 3 == 0) surface(3, 5.0213f, 1.0f);
                if (p % 6 == 4) surface(2, 7.0f + 0.01f * t, k % 2 ? 0.5f : 0.52f);
                if (p % 7 == 5) {
                    Added a{};
                    a.at = {x, y, deep::Mask(1) << k};
                    a.object = -1;
                    a.v.tFront = 4.0f;
                    a.v.tBack = 5.0f;
                    a.v.alpha = 0.1f;
                    a.v.color = glm::vec3(0.01f, 0.02f, 0.03f);
                    out.push_back(a);
                }
            }
    std::shuffle(out.begin(), out.end(), rng);
    return out;
}

void addAll(TileSamples& ts, const std::vector<Added>& hits) {
    for (Added a : hits) {
        if (a.object < 0) {
            ts.addVolume(a.at, {a.v});
        } else {
            a.s.values = a.values;
            ts.addSurface(a.at, a.object, a.s);
        }
    }
}

bool sameFloats(const float* a, const float* b, std::size_t n) {
    return std::memcmp(a, b, n * sizeof(float)) == 0;
}

void expectSameTile(const deep::CollapsedTile& a, const deep::CollapsedTile& b) {
    for (int y = kTile.min.y; y <= kTile.max.y; ++y)
        for (int x = kTile.min.x; x <= kTile.max.x; ++x)
            ASSERT_EQ(a.sampleCount(x, y), b.sampleCount(x, y)) << x << "," << y;
    const std::size_t n = a.sampleCount();
    ASSERT_EQ(n, b.sampleCount());
    EXPECT_TRUE(sameFloats(a.zFront(), b.zFront(), n));
    EXPECT_TRUE(sameFloats(a.zBack(), b.zBack(), n));
    EXPECT_TRUE(sameFloats(a.alpha(), b.alpha(), n));
    EXPECT_TRUE(sameFloats(a.values(), b.values(), n * std::size_t(a.channelCount())));
    EXPECT_TRUE(std::equal(a.masks(), a.masks() + n, b.masks()));
    EXPECT_TRUE(std::equal(a.flags(), a.flags() + n, b.flags()));
    EXPECT_TRUE(std::equal(a.ids(), a.ids() + n, b.ids()));
}

TEST(PixelHitBuckets, ScatteredHitsFoldedGiveTheAccumulatorsTile) {
    const Scene scene = fourObjects();
    const OutputLayout layout = makeOutputLayout(AovSet{}, false);
    ASSERT_EQ(layout.valueCount, 3);
    RenderOptions options;
    for (unsigned seed = 1; seed <= 3; ++seed) {
        SCOPED_TRACE(seed);
        const std::vector<Added> hits = scattered(seed);
        // The reference: the hits straight into an accumulator, in their scattered order.
        deep::TileAccumulator acc(kTile, layout.valueCount, options.collapse);
        for (const Added& a : hits) {
            deep::Hit h;
            h.mask = a.at.mask;
            if (a.object < 0) {
                h.zFront = a.v.tFront, h.zBack = a.v.tBack, h.alpha = a.v.alpha;
                h.values = &a.v.color[0];
                h.flags = deep::kFlagsNone;
                h.id = scene.media[0].id;
            } else {
                const Object& o = scene.objects[std::size_t(a.object)];
                h.zFront = h.zBack = a.s.depth, h.alpha = a.s.alpha;
                h.values = a.values;
                h.flags = deep::kFlagHardSurface | (o.matte ? deep::kFlagMatte : deep::Flags(0));
                h.id = o.id;
                h.normal = std::array<float, 3>{0, 0, 1};
            }
            acc.addHit(a.at.x, a.at.y, h);
        }
        deep::CollapsedTile reference;
        acc.collapse(reference);

        TileSamples ts;
        ts.start(scene, layout, options, kTile); // deep::HitOrder::Any: bucketed
        addAll(ts, hits);
        deep::CollapsedTile out;
        ts.collapse(out);
        expectSameTile(reference, out);
        // Most hits never reached the accumulator: the planes' pixels fold whole.
        EXPECT_GT(ts.foldedHits(), hits.size() / 2);
        EXPECT_EQ(ts.stats().inputSamples, hits.size());
    }
}

TEST(PixelHitBuckets, NotUsedWhereThePreclustersAreOff) {
    const Scene scene = fourObjects();
    const OutputLayout layout = makeOutputLayout(AovSet{}, false);
    RenderOptions options;
    options.collapse.depthTolerance = 0.0f; // the exact collapse
    const std::vector<Added> hits = scattered(4);
    TileSamples ts;
    ts.start(scene, layout, options, kTile);
    addAll(ts, hits);
    deep::CollapsedTile out;
    ts.collapse(out);
    EXPECT_EQ(ts.foldedHits(), 0u);
    EXPECT_EQ(ts.stats().inputSamples, hits.size());
}

} // namespace
} // namespace render
