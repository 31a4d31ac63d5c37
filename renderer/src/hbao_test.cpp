#include "hbao.h"

#include "render.h"
#include "scene_json.h"
#include "world_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace render {
namespace {

struct Buffers {
    Scene scene;
    std::vector<ObjectGeometry> geometry;
    std::unique_ptr<RayTracer> tracer;
    std::unique_ptr<CameraModel> camera;
    SubpixelBuffer buffer;
};

std::unique_ptr<Buffers> buffersOf(const std::string& json, int texelsPerPixel = 8) {
    auto b = std::make_unique<Buffers>();
    b->scene = parseScene(json, "t.json");
    b->geometry = buildWorldGeometry(b->scene);
    b->tracer = std::make_unique<RayTracer>(b->geometry);
    b->camera = std::make_unique<CameraModel>(b->scene.camera);
    const SamplePattern pattern(64, 0, 0, 0.5);
    const deep::Box2i w(Imath::V2i(0, 0),
                        Imath::V2i(b->scene.camera.width - 1, b->scene.camera.height - 1));
    b->buffer = buildSubpixelBuffer(*b->tracer, *b->camera, pattern, w, texelsPerPixel, 1);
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

TEST(Hbao, AnOpenPlaneIsUnoccludedAtPixelResolution) {
    for (int texels : {1, 2}) {
        const auto b = buffersOf(std::string(kFloor) + "]}", texels);
        ASSERT_EQ(b->buffer.width, 24 * texels);
        HbaoOptions o;
        o.radius = 1.0f;
        o.texelsPerPixel = texels;
        int seen = 0;
        for (bool blur : {false, true}) {
            o.blur = blur;
            const std::vector<float> ao = computeHbao(b->buffer, *b->camera, o);
            for (std::size_t i = 0; i < ao.size(); ++i) {
                if (!std::isfinite(b->buffer.depth[i])) continue;
                ASSERT_FLOAT_EQ(ao[i], 1.0f) << i;
                ++seen;
            }
        }
        EXPECT_GT(seen, 24 * 16 * texels * texels); // most of the frame is floor
        const std::vector<float> obs =
            rayTracedAoBuffer(b->buffer, *b->tracer, 1.0f, 16, 1, 1, AoQuantity::Obscurance);
        for (float v : obs) ASSERT_FLOAT_EQ(v, 1.0f);
    }
}

TEST(Hbao, BufferResolutionIsOneTwoFourOrEight) {
    const auto b = buffersOf(std::string(kFloor) + "]}", 1);
    const SamplePattern pattern(64, 0, 0, 0.5);
    const deep::Box2i w(Imath::V2i(0, 0), Imath::V2i(3, 3));
    EXPECT_THROW(buildSubpixelBuffer(*b->tracer, *b->camera, pattern, w, 3, 1),
                 std::invalid_argument);
    EXPECT_THROW(buildSubpixelBuffer(*b->tracer, *b->camera, pattern, w, 16, 1),
                 std::invalid_argument);
}

// A floor meeting a wall at a right angle, seen from the front: at the corner line the wall
// covers half the hemisphere at distance 0, so the obscurance (W = 1 there) and the visibility
// are both 1/2; a radius away from the wall both are 1.
TEST(Hbao, ACornerIsHalfOccludedAtPixelResolution) {
    const auto b = buffersOf(
        R"({"camera": {"resolution": [96, 64], "fov": 50, "position": [0, 3, 4],
        "look_at": [0, 0, 0]}, "objects": [
        {"type": "quad", "size": [40, 40], "transform": {"rotate": [-90, 0, 0]}},
        {"type": "quad", "size": [40, 40]}]})",
        1);
    const auto fine = buffersOf(
        R"({"camera": {"resolution": [96, 64], "fov": 50, "position": [0, 3, 4],
        "look_at": [0, 0, 0]}, "objects": [
        {"type": "quad", "size": [40, 40], "transform": {"rotate": [-90, 0, 0]}},
        {"type": "quad", "size": [40, 40]}]})",
        8);
    HbaoOptions o;
    o.radius = 1.0f;
    o.blur = false;
    o.angleBiasDegrees = 0;
    o.directions = o.steps = 16;
    const std::vector<float> hbao = computeHbao(b->buffer, *b->camera, o);
    const std::vector<float> obs =
        rayTracedAoBuffer(b->buffer, *b->tracer, 1.0f, 256, 3, 0, AoQuantity::Obscurance);
    const std::vector<float> vis =
        rayTracedAoBuffer(b->buffer, *b->tracer, 1.0f, 256, 3, 0, AoQuantity::Visibility);
    const std::vector<float> hf =
        heightfieldObscuranceBuffer(b->buffer, fine->buffer, *b->camera, 1.0f, 256, 32, 3, 0);
    double sum[2][4] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    int n[2] = {0, 0};
    for (std::size_t i = 0; i < hbao.size(); ++i) {
        const glm::vec3 p = b->buffer.position[i];
        if (!std::isfinite(b->buffer.depth[i]) || p.y > 1e-3f || std::abs(p.x) > 1.5f) continue;
        const int k = p.z < 0.08f ? 0 : p.z > 1.2f && p.z < 1.6f ? 1 : -1;
        if (k < 0) continue;
        sum[k][0] += hbao[i], sum[k][1] += obs[i], sum[k][2] += vis[i], sum[k][3] += hf[i], ++n[k];
    }
    std::printf("near the corner: hbao %.4f obscurance %.4f visibility %.4f depth-buffer %.4f\n",
                sum[0][0] / n[0], sum[0][1] / n[0], sum[0][2] / n[0], sum[0][3] / n[0]);
    ASSERT_GT(n[0], 4);
    ASSERT_GT(n[1], 4);
    for (int k = 0; k < 2; ++k)
        for (double& v : sum[k]) v /= n[k];
    // Near the corner (floor points up to 0.08 from the wall): a little above 1/2.
    EXPECT_NEAR(sum[0][1], 0.5, 0.06);
    EXPECT_NEAR(sum[0][2], 0.5, 0.06);
    EXPECT_GT(sum[0][1], 0.5);
    EXPECT_NEAR(sum[0][3], sum[0][1], 0.03); // the depth buffer sees the whole wall
    EXPECT_NEAR(sum[0][0], sum[0][1], 0.03); // HBAO estimates the obscurance
    for (int m = 0; m < 4; ++m) EXPECT_NEAR(sum[1][m], 1.0, 1e-5) << m;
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
