// Pre-clusters against the collapse alone: the same hits, pixel by pixel, give the same tile bit
// for bit, and the hits that can be folded are.
#include "hit_preclusters.h"
#include "render.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

namespace render {
namespace {

constexpr int kValues = 4;

struct TestHit {
    deep::Hit hit;
    std::vector<float> values;
};

// Everything a collapsed tile holds, for comparison.
struct TileBits {
    std::vector<std::uint32_t> counts;
    std::vector<float> zf, zb, alpha, values;
    std::vector<deep::Mask> masks;
    std::vector<deep::Flags> flags;
    std::vector<std::uint32_t> ids;
};

TileBits bitsOf(const deep::CollapsedTile& t) {
    TileBits b;
    const deep::Box2i& box = t.tile();
    for (int y = box.min.y; y <= box.max.y; ++y)
        for (int x = box.min.x; x <= box.max.x; ++x) b.counts.push_back(t.sampleCount(x, y));
    const std::size_t n = t.sampleCount();
    b.zf.assign(t.zFront(), t.zFront() + n);
    b.zb.assign(t.zBack(), t.zBack() + n);
    b.alpha.assign(t.alpha(), t.alpha() + n);
    b.values.assign(t.values(), t.values() + n * kValues);
    b.masks.assign(t.masks(), t.masks() + n);
    b.flags.assign(t.flags(), t.flags() + n);
    b.ids.assign(t.ids(), t.ids() + n);
    return b;
}

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void expectSame(const TileBits& a, const TileBits& b) {
    EXPECT_EQ(a.counts, b.counts);
    EXPECT_TRUE(sameBits(a.zf, b.zf));
    EXPECT_TRUE(sameBits(a.zb, b.zb));
    EXPECT_TRUE(sameBits(a.alpha, b.alpha));
    EXPECT_TRUE(sameBits(a.values, b.values));
    EXPECT_EQ(a.masks, b.masks);
    EXPECT_EQ(a.flags, b.flags);
    EXPECT_EQ(a.ids, b.ids);
}

// One ray a subpixel of every pixel of a 4x4 tile: per pixel a mix chosen by `kind` of planes
// (tilted within or beyond the depth tolerance), a second object crossing the first, back faces,
// a matte, a volume segment, varying alpha, and two layers of one object in a subpixel.
std::vector<std::vector<TestHit>> makePixels(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.05f, 1.0f);
    std::vector<std::vector<TestHit>> pixels(16);
    for (int p = 0; p < 16; ++p) {
        const int kind = p % 8;
        for (int s = 0; s < 64; ++s) {
            auto add = [&](float z, std::uint32_t id, float alpha, deep::Flags flags) {
                TestHit h;
                h.values = {u(rng), u(rng), u(rng), u(rng)};
                h.hit.mask = deep::Mask(1) << s;
                h.hit.zFront = h.hit.zBack = z;
                h.hit.alpha = alpha;
                h.hit.flags = flags;
                h.hit.id = id;
                h.hit.normal = std::array<float, 3>{0.0f, 0.0f, 1.0f};
                pixels[std::size_t(p)].push_back(h);
            };
            const float t = float(s) / 63.0f;
            const float spread = kind == 1 || kind == 5 ? 0.3f : 0.02f; // beyond 1% of 5: 0.05
            add(5.0f + spread * t + 0.001f * u(rng), 1, 1.0f, deep::kFlagHardSurface);
            add(9.0f + 0.03f * t, 1, 1.0f, deep::kFlagHardSurface); // the back face
            if (kind == 2 && p < 8) // another object through the first
                add(5.01f + 0.01f * u(rng), 2, 1.0f, deep::kFlagHardSurface);
            if (kind == 2 && p >= 8) // another object just behind, within the tolerance
                add(5.03f + 0.01f * t, 2, 1.0f, deep::kFlagHardSurface);
            if (kind == 3 && s % 3 == 0) // a matte nearby
                add(5.02f, 3, 1.0f, deep::kFlagHardSurface | deep::kFlagMatte);
            if (kind == 4) // varying alpha on a third surface
                add(7.0f + 0.01f * t, 4, s % 2 ? 0.5f : 0.52f, deep::kFlagHardSurface);
            if (kind == 6 && s < 8) // two layers of one object in one subpixel
                add(5.011f, 1, p < 8 ? 0.5f : 1.0f, deep::kFlagHardSurface);
            if (kind == 7) { // a volume segment in front
                TestHit v;
                v.values = {0.01f, 0.01f, 0.01f, 0.0f};
                v.hit.mask = deep::Mask(1) << s;
                v.hit.zFront = 4.0f;
                v.hit.zBack = 5.0f;
                v.hit.alpha = 0.1f;
                v.hit.flags = deep::kFlagsNone;
                v.hit.id = 9;
                pixels[std::size_t(p)].push_back(v);
            }
        }
        std::shuffle(pixels[std::size_t(p)].begin(), pixels[std::size_t(p)].end(), rng);
    }
    return pixels;
}

const deep::Box2i kTile(Imath::V2i(0, 0), Imath::V2i(3, 3));

TileBits collapseDirect(const std::vector<std::vector<TestHit>>& pixels,
                        const deep::CollapseOptions& o) {
    deep::TileAccumulator acc(kTile, kValues, o);
    acc.reset(kTile, deep::HitOrder::PixelByPixel);
    for (int p = 0; p < 16; ++p)
        for (TestHit h : pixels[std::size_t(p)]) {
            h.hit.values = h.values.data();
            acc.addHit(p % 4, p / 4, h.hit);
        }
    deep::CollapsedTile out;
    acc.collapse(out);
    return bitsOf(out);
}

TileBits collapseFolded(const std::vector<std::vector<TestHit>>& pixels,
                        const deep::CollapseOptions& o, std::vector<std::uint64_t>& saved) {
    deep::TileAccumulator acc(kTile, kValues, o);
    acc.reset(kTile, deep::HitOrder::PixelByPixel);
    HitPreclusters pre;
    pre.configure(o, kValues, true);
    for (int p = 0; p < 16; ++p) {
        const std::uint64_t before = pre.saved();
        for (TestHit h : pixels[std::size_t(p)]) {
            h.hit.values = h.values.data();
            pre.add(acc, p % 4, p / 4, h.hit);
        }
        pre.flush(acc, p % 4, p / 4);
        saved.push_back(pre.saved() - before);
    }
    deep::CollapsedTile out;
    acc.collapse(out);
    return bitsOf(out);
}

TEST(HitPreclusters, SameTileAsTheCollapseAlone) {
    const deep::CollapseOptions o = RenderOptions::defaultCollapse();
    for (unsigned seed = 1; seed <= 5; ++seed) {
        SCOPED_TRACE(seed);
        const auto pixels = makePixels(seed);
        std::vector<std::uint64_t> saved;
        expectSame(collapseDirect(pixels, o), collapseFolded(pixels, o, saved));
        // A plane within the tolerance and its back face: 128 hits as 2 samples.
        EXPECT_EQ(saved[0], 126u);
        // Planes spread beyond the tolerance: clustered here by the collapse's sweep.
        EXPECT_GT(saved[1], 100u);
        // The crossing object: both objects' hits go to the collapse (the back face folds).
        EXPECT_EQ(saved[2], 63u);
        // The object just behind, apart in depth: three clusters of 64 hits.
        EXPECT_EQ(saved[10], 189u);
    }
}

TEST(HitPreclusters, SameTileWithAbsoluteDepthAndColourTolerance) {
    deep::CollapseOptions o = RenderOptions::defaultCollapse();
    o.depthRelative = false;
    o.depthTolerance = 0.04f;
    o.colorTolerance = 0.5f;
    const auto pixels = makePixels(11);
    std::vector<std::uint64_t> saved;
    expectSame(collapseDirect(pixels, o), collapseFolded(pixels, o, saved));
}

// One pixel of 10,000 hits of as many objects at random depths, one subpixel each: every hit a
// pre-cluster of its own, the tile the collapse's own.
TEST(HitPreclusters, TenThousandObjectsInOnePixelGiveTheCollapsesTile) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> depth(1.0f, 100.0f), u(0.05f, 1.0f);
    std::vector<std::vector<TestHit>> pixels(16);
    for (std::uint32_t i = 0; i < 10000; ++i) {
        TestHit h;
        h.values = {u(rng), u(rng), u(rng), u(rng)};
        h.hit.mask = deep::Mask(1) << (rng() % 64);
        h.hit.zFront = h.hit.zBack = depth(rng);
        h.hit.alpha = 1.0f;
        h.hit.flags = deep::kFlagHardSurface;
        h.hit.id = i;
        pixels[0].push_back(h);
    }
    const deep::CollapseOptions o = RenderOptions::defaultCollapse();
    std::vector<std::uint64_t> saved;
    expectSame(collapseDirect(pixels, o), collapseFolded(pixels, o, saved));
    EXPECT_EQ(saved[0], 0u);
}

TEST(HitPreclusters, OffForTheExactCollapseAndTheSampleLimit) {
    HitPreclusters pre;
    pre.configure(RenderOptions::exactCollapse(), kValues, true);
    EXPECT_FALSE(pre.enabled());
    deep::CollapseOptions k = RenderOptions::defaultCollapse();
    k.maxSamples = 16;
    pre.configure(k, kValues, true);
    EXPECT_FALSE(pre.enabled());
    pre.configure(RenderOptions::defaultCollapse(), kValues, false);
    EXPECT_FALSE(pre.enabled());
    pre.configure(RenderOptions::defaultCollapse(), kValues, true);
    EXPECT_TRUE(pre.enabled());
}

} // namespace
} // namespace render
