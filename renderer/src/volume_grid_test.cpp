// The per-pixel depth grid for volume segments: its bins, and that a ray's segments put on it
// flatten with the ray's surfaces exactly as the ray's own segments do.
#include "volume_grid.h"

#include "lights.h"
#include "one_pixel.h"
#include "ray_tracer.h"
#include "render.h"
#include "scene_json.h"
#include "world_geometry.h"

#include <deep/deep_image.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <set>

namespace render {
namespace {

TEST(VolumeGrid, ChainsSurfaceDepthsIntoPaddedEventBins) {
    std::vector<float> depths = {7.0f, 5.04f, 5.0f, 5.02f}, grid;
    pixelDepthGrid(depths, {}, grid); // chain within 1% of the depth, pad 0.25%
    ASSERT_EQ(grid.size(), 4u);
    EXPECT_FLOAT_EQ(grid[0], 5.0f * (1 - 0.0025f));
    EXPECT_FLOAT_EQ(grid[1], 5.04f * (1 + 0.0025f));
    EXPECT_FLOAT_EQ(grid[2], 7.0f * (1 - 0.0025f));
    EXPECT_FLOAT_EQ(grid[3], 7.0f * (1 + 0.0025f));
    depths = {1.0f, 1.0105f}; // further apart than 1% of 1.0: two chains
    pixelDepthGrid(depths, {}, grid);
    EXPECT_EQ(grid.size(), 4u);
    depths.clear();
    pixelDepthGrid(depths, {}, grid);
    EXPECT_TRUE(grid.empty());
}

TEST(VolumeGrid, RepeatedDepthsChangeNoBin) {
    // PixelMedia gives each ray's depth once; the grid is the one of every repeat kept.
    std::vector<float> once = {5.0f, 5.03f, 5.06f, 5.2f, 9.0f}, repeated, a, b;
    for (float d : once) repeated.insert(repeated.end(), {d, d, d});
    std::reverse(repeated.begin(), repeated.end());
    pixelDepthGrid(once, {}, a);
    pixelDepthGrid(repeated, {}, b);
    ASSERT_EQ(a.size(), 6u); // chains [5, 5.06], [5.2] and [9]
    EXPECT_EQ(a, b);
}

TEST(VolumeGrid, SortsAPixelsManyDepthsAsStdSort) {
    // 64 rays' depths (the radix sort's range): spread over several exponents, with repeats.
    std::vector<float> depths;
    std::uint32_t state = 7;
    for (int i = 0; i < 400; ++i) {
        state = state * 1664525u + 1013904223u;
        depths.push_back(0.5f + float(state >> 8) * (60.0f / 16777216.0f));
        if (i % 5 == 0) depths.push_back(depths.back());
    }
    std::vector<float> want = depths, grid, wantGrid;
    std::sort(want.begin(), want.end());
    pixelDepthGrid(depths, {}, grid);
    EXPECT_EQ(depths, want); // sorted in place
    pixelDepthGrid(want, {}, wantGrid);
    EXPECT_EQ(grid, wantGrid);
    EXPECT_GT(grid.size(), 4u);
}

// The ray's segments in front of its hits as opaque grey surfaces, flattened.
std::array<float, 4> flattenPixel(const std::vector<VolumeSegment>& segs,
                                  const std::vector<SurfaceHit>& hits) {
    std::vector<testing::OpaqueSurface> surfaces;
    for (const SurfaceHit& h : hits) surfaces.push_back({h.t, glm::vec3(0.5f)});
    return testing::flattenOnePixel(testing::onePixel(segs, surfaces));
}

TEST(VolumeGrid, BinnedSegmentsFlattenAsTheRaysOwnSegments) {
    // A spot projecting the gobo through fog onto a floor and a wall at the fog's faces, a ball
    // in the fog casting a shadow: every kind of cut (shadow, cone, texture, surfaces).
    Scene scene = parseScene(R"({
      "lights": [{"type": "spot", "position": [0.5, 4, 1], "look_at": [0, 0, 0], "cone_angle": 30,
                  "texture": "../textures/gobo.png", "intensity": 40}],
      "objects": [
        {"type": "quad", "size": [12, 12], "transform": {"rotate": [-90, 0, 0]}},
        {"type": "quad", "size": [12, 6], "transform": {"translate": [0, 3, -3]}},
        {"type": "sphere", "radius": 0.5, "transform": {"translate": [0.2, 1.6, 0]}}],
      "media": [{"type": "box", "size": [8, 4, 6], "transform": {"translate": [0, 2, 0]},
                 "scattering": 0.3, "absorption": 0.05, "g": 0.3}]})",
                             std::string(DEEP_SOURCE_DIR) + "/samples/scenes/test.json");
    const std::vector<ObjectGeometry> geometry = buildWorldGeometry(scene);
    const RayTracer tracer(geometry);
    const LightSet lights(scene);
    const VolumeIntegrator vol(scene, lights, tracer, {});
    // One "pixel": 16 rays from the camera through a small patch across the ball's silhouette
    // (some rays hit the ball, the others the wall behind it or the floor).
    const glm::vec3 eye(0, 2, 8);
    std::vector<glm::vec3> dirs;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            dirs.push_back(
                glm::normalize(glm::vec3(0.2f + 0.5f + 0.03f * i, 1.6f + 0.03f * j, 0) - eye));
    std::vector<std::vector<SurfaceHit>> hits(dirs.size());
    std::vector<std::vector<VolumeSegment>> raw(dirs.size());
    std::vector<float> depths, grid;
    for (std::size_t r = 0; r < dirs.size(); ++r) {
        tracer.allHits(eye, dirs[r], 0, 1e30f, 0, 64, hits[r]);
        std::vector<float> cuts;
        for (const SurfaceHit& h : hits[r]) cuts.push_back(h.t);
        vol.integrate(eye, dirs[r], 0, 1e30f, 0, cuts, raw[r]);
        depths.insert(depths.end(), cuts.begin(), cuts.end());
        for (const VolumeSegment& s : raw[r]) depths.insert(depths.end(), {s.tFront, s.tBack});
    }
    pixelDepthGrid(depths, {}, grid);
    ASSERT_GE(grid.size(), 6u);
    std::set<std::pair<float, float>> own, binned; // distinct depth ranges over the rays
    std::size_t insertions = 0;
    for (std::size_t r = 0; r < dirs.size(); ++r) {
        std::vector<VolumeSegment> bins;
        const float firstOpaque = hits[r].empty() ? HUGE_VALF : hits[r].front().t;
        binSegments(raw[r], grid, firstOpaque, bins);
        for (const VolumeSegment& s : raw[r]) own.emplace(s.tFront, s.tBack);
        for (const VolumeSegment& s : bins) binned.emplace(s.tFront, s.tBack);
        // What the ray shows is unchanged: its segments and surfaces flatten the same.
        const auto want = flattenPixel(raw[r], hits[r]), got = flattenPixel(bins, hits[r]);
        for (int c = 0; c < 4; ++c)
            EXPECT_NEAR(got[c], want[c], 2e-6 + 2e-6 * want[c]) << r << "," << c;
        // Every binned segment is one bin: an event bin exactly, or inside a gap bin. A surface
        // of another element merged into a gap bin later splits it as it would have split the
        // ray's own segment there (the log law is consistent), so the flatten is the same.
        for (const VolumeSegment& s : bins) {
            const auto at = std::upper_bound(grid.begin(), grid.end(), 0.5f * (s.tFront + s.tBack));
            const std::size_t k = std::size_t(at - grid.begin());
            if (k % 2 == 1) {
                EXPECT_EQ(s.tFront, grid[k - 1]);
                EXPECT_EQ(s.tBack, grid[k]);
                continue;
            }
            EXPECT_GE(s.tFront, k == 0 ? 0.0f : grid[k - 1]);
            EXPECT_LE(s.tBack, k == grid.size() ? HUGE_VALF : grid[k]);
            std::vector<SurfaceHit> merged = hits[r];
            SurfaceHit inserted;
            inserted.t = 0.5f * (s.tFront + s.tBack);
            merged.push_back(inserted);
            const auto a = flattenPixel(raw[r], merged), b = flattenPixel(bins, merged);
            for (int c = 0; c < 4; ++c)
                EXPECT_NEAR(b[c], a[c], 2e-6 + 2e-6 * a[c])
                    << r << "," << c << " at " << inserted.t;
            ++insertions;
        }
        // Every surface hit lies strictly inside an event bin.
        for (const SurfaceHit& h : hits[r]) {
            const std::size_t k =
                std::size_t(std::upper_bound(grid.begin(), grid.end(), h.t) - grid.begin());
            EXPECT_EQ(k % 2, 1u) << h.t;
            if (k % 2 == 1) EXPECT_GT(h.t, grid[k - 1]);
        }
    }
    EXPECT_GT(insertions, dirs.size());
    // What the collapse can merge: segments of equal depths, one a bin of the grid here.
    std::printf("distinct segment depths: %zu on the rays' own cuts, %zu on the grid (%zu bins, "
                "%zu rays)\n",
                own.size(), binned.size(), grid.size() + 1, dirs.size());
    EXPECT_LE(binned.size(), grid.size() + 1);
    EXPECT_LT(2 * binned.size(), own.size());
}

// The grid is built from one pixel's rays only: crops, tiles and threads give the same bits.
TEST(VolumeGrid, RenderDoesNotDependOnCropsTilesOrThreads) {
    Scene scene = loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/fog_spot.json");
    scene.camera.width = 48;
    scene.camera.height = 27;
    for (VisibilityMode mode : {VisibilityMode::Ray, VisibilityMode::Micropolygon}) {
        RenderOptions whole, crop;
        whole.mode = crop.mode = mode;
        whole.samplesPerPixel = crop.samplesPerPixel = 4;
        whole.threads = 2, whole.tileSize = 7;
        crop.threads = 1;
        crop.crop = deep::Box2i(Imath::V2i(17, 5), Imath::V2i(35, 20));
        const deep::DeepImage a = renderDeep(scene, whole), b = renderDeep(scene, crop);
        std::size_t volumes = 0, mismatches = 0;
        for (int y = 5; y <= 20; ++y)
            for (int x = 17; x <= 35; ++x) {
                const deep::SampleRange ra = a.samples(x, y), rb = b.samples(x, y);
                if (ra.count != rb.count) {
                    ++mismatches;
                    continue;
                }
                auto same = [&](const auto* pa, const auto* pb) {
                    return std::memcmp(pa + ra.begin, pb + rb.begin, ra.count * sizeof(*pa)) == 0;
                };
                bool ok = same(a.zFront(), b.zFront()) && same(a.zBack(), b.zBack()) &&
                          same(a.masks(), b.masks()) && same(a.flags(), b.flags());
                for (int c = 0; c < a.channelCount(); ++c)
                    ok = ok && same(a.channelData(c), b.channelData(c));
                mismatches += ok ? 0 : 1;
                for (std::size_t i = ra.begin; i < ra.end(); ++i)
                    volumes += a.flags()[i] == deep::kFlagsNone ? 1 : 0;
            }
        EXPECT_EQ(mismatches, 0u) << int(mode);
        EXPECT_GT(volumes, 0u);
    }
}

} // namespace
} // namespace render
