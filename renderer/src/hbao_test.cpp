#include "hbao.h"

#include "render.h"
#include "scene_json.h"
#include "world_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace render {
namespace {

struct Buffers {
    Scene scene;
    std::vector<ObjectGeometry> geometry;
    std::unique_ptr<RayTracer> tracer;
    std::unique_ptr<CameraModel> camera;
    SubpixelBuffer buffer;
};

std::unique_ptr<Buffers> buffersOf(const std::string& json, bool half = false) {
    auto b = std::make_unique<Buffers>();
    b->scene = parseScene(json, "t.json");
    b->geometry = buildWorldGeometry(b->scene);
    b->tracer = std::make_unique<RayTracer>(b->geometry);
    b->camera = std::make_unique<CameraModel>(b->scene.camera);
    const SamplePattern pattern(64, 0, 0, 0.5);
    const deep::Box2i w(Imath::V2i(0, 0),
                        Imath::V2i(b->scene.camera.width - 1, b->scene.camera.height - 1));
    b->buffer = buildSubpixelBuffer(*b->tracer, *b->camera, pattern, w, half, 1);
    return b;
}

const char* kFloor =
    R"({"camera": {"resolution": [24, 16], "fov": 50, "position": [0, 3, 4], "look_at": [0, 0, 0]},
    "objects": [{"type": "quad", "size": [40, 40], "transform": {"rotate": [-90, 0, 0]}})";

TEST(Hbao, AnOpenPlaneIsUnoccluded) {
    const auto b = buffersOf(std::string(kFloor) + "]}");
    HbaoOptions o;
    o.radius = 1.0f;
    for (bool blur : {false, true}) {
        o.blur = blur;
        const std::vector<float> ao = computeHbao(b->buffer, *b->camera, o);
        for (std::size_t i = 0; i < ao.size(); ++i)
            if (std::isfinite(b->buffer.depth[i])) ASSERT_FLOAT_EQ(ao[i], 1.0f) << i;
    }
    const std::vector<float> ref = rayTracedAoBuffer(b->buffer, *b->tracer, 1.0f, 16, 1);
    for (float v : ref) ASSERT_FLOAT_EQ(v, 1.0f);
}

TEST(Hbao, OcclusionGrowsTowardsAnOccluderLikeTheReference) {
    // A box standing on the floor: AO on the floor falls towards the box in both methods.
    const auto b = buffersOf(
        std::string(kFloor) +
        R"(, {"type": "box", "size": [1, 1, 1], "transform": {"translate": [0, 0.5, 0]}}]})");
    HbaoOptions o;
    o.radius = 1.0f;
    o.blur = false;
    const std::vector<float> ao = computeHbao(b->buffer, *b->camera, o);
    const std::vector<float> ref = rayTracedAoBuffer(b->buffer, *b->tracer, 1.0f, 256, 1);
    // Floor texels binned by distance from the box's footprint.
    double h[3] = {0, 0, 0}, r[3] = {0, 0, 0};
    int n[3] = {0, 0, 0};
    for (int y = 0; y < b->buffer.height; ++y)
        for (int x = 0; x < b->buffer.width; ++x) {
            const std::size_t i = b->buffer.index(x, y);
            const glm::vec3 p = b->buffer.position[i];
            if (!std::isfinite(b->buffer.depth[i]) || p.y > 1e-3f) continue; // floor only
            const float d = std::max(std::abs(p.x), std::abs(p.z)) - 0.5f;
            const int bin = d < 0.15f ? 0 : d < 0.5f ? 1 : d > 1.2f ? 2 : -1;
            if (bin < 0) continue;
            h[bin] += ao[i], r[bin] += ref[i], ++n[bin];
        }
    for (int k = 0; k < 3; ++k) {
        ASSERT_GT(n[k], 0);
        h[k] /= n[k], r[k] /= n[k];
    }
    EXPECT_LT(r[0], r[1]);
    EXPECT_LT(r[1], r[2]);
    EXPECT_NEAR(r[2], 1.0, 1e-6);
    EXPECT_LT(h[0], h[1]);
    EXPECT_LT(h[1], h[2] + 1e-6);
    EXPECT_NEAR(h[2], 1.0, 0.02);
    EXPECT_LT(h[0], 0.95); // HBAO sees the contact; lighter than the reference (docs/results/ao.md)
    EXPECT_GE(h[0], r[0] - 0.05);
}

TEST(Hbao, SampleValueIsTheMeanOverItsMask) {
    SubpixelBuffer b;
    b.window = deep::Box2i(Imath::V2i(3, 5), Imath::V2i(3, 5));
    b.perPixel = 8, b.width = 8, b.height = 8;
    std::vector<float> ao(64);
    for (int ty = 0; ty < 8; ++ty)
        for (int tx = 0; tx < 8; ++tx)
            ao[std::size_t(ty * 8 + tx)] = tx < 4 ? 0.0f : 1.0f; // left half dark
    EXPECT_FLOAT_EQ(aoUnderMask(b, ao, 3, 5, deep::kMaskLeftHalf), 0.0f);
    EXPECT_FLOAT_EQ(aoUnderMask(b, ao, 3, 5, deep::kMaskRightHalf), 1.0f);
    EXPECT_FLOAT_EQ(aoUnderMask(b, ao, 3, 5, deep::kMaskFull), 0.5f);
    for (int ty = 0; ty < 8; ++ty)
        for (int tx = 0; tx < 8; ++tx)
            ao[std::size_t(ty * 8 + tx)] = ty < 4 ? 0.0f : 1.0f; // top rows dark
    EXPECT_FLOAT_EQ(aoUnderMask(b, ao, 3, 5, deep::kMaskTopHalf),
                    0.0f); // sy counts from the bottom
    EXPECT_FLOAT_EQ(aoUnderMask(b, ao, 3, 5, deep::kMaskBottomHalf), 1.0f);
}

TEST(Hbao, RenderedCropEqualsTheFrame) {
    Scene scene = loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/pbr_sweep.json");
    scene.camera.width = 48, scene.camera.height = 27;
    RenderOptions full;
    full.shading.ao = AoMethod::Hbao;
    full.aovs.ao = true;
    full.samplesPerPixel = 16;
    RenderOptions crop = full;
    crop.crop = deep::Box2i(Imath::V2i(10, 8), Imath::V2i(30, 20));
    const deep::DeepImage a = renderDeep(scene, full), b = renderDeep(scene, crop);
    const int c = a.findChannel("ao");
    ASSERT_GE(c, 0);
    int differing = 0;
    for (int y = 8; y <= 20; ++y)
        for (int x = 10; x <= 30; ++x) {
            const auto ra = a.samples(x, y), rb = b.samples(x, y);
            ASSERT_EQ(ra.count, rb.count);
            if (std::memcmp(a.channelData(c) + ra.begin, b.channelData(c) + rb.begin,
                            ra.count * sizeof(float)))
                ++differing;
        }
    EXPECT_EQ(differing, 0);
}

} // namespace
} // namespace render
