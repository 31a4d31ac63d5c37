#include "shadow_map.h"

#include "lights.h"

#include "scene_json.h"
#include "world_geometry.h"

#include <gtest/gtest.h>

namespace render {
namespace {

// A unit box on a floor, lit from above by one light of each kind.
Scene sceneWith(const std::string& light) {
    return parseScene(R"({"lights": [)" + light + R"(], "objects": [
        {"type": "quad", "size": [20, 20], "transform": {"rotate": [-90, 0, 0]}},
        {"type": "box", "size": [1, 1, 1], "transform": {"translate": [0, 0.5, 0]}}]})",
                      "t.json");
}

TEST(ShadowMaps, AgreeWithShadowRaysAwayFromEdges) {
    for (const char* light :
         {R"({"type": "spot", "position": [0, 5, 0], "look_at": [0, 0, 0], "cone_angle": 40})",
          R"({"type": "point", "position": [0.3, 4, 0.2]})",
          R"({"type": "directional", "direction": [0.1, -1, 0.05]})"}) {
        const Scene scene = sceneWith(light);
        const auto geometry = buildWorldGeometry(scene);
        const RayTracer tracer(geometry);
        const ShadowMaps maps(scene, geometry, tracer, 512, 0.005f, 1);
        const LightSet lights(scene);
        int checked = 0;
        for (float x = -2.95f; x < 3; x += 0.1f)
            for (float z = -2.95f; z < 3; z += 0.1f) {
                const glm::vec3 p(x, 0, z);
                LightSample ls;
                if (!lights.sample(0, p, ls)) continue;
                // The shadow ray's answer here and a little around: only points far from an edge.
                auto visible = [&](const glm::vec3& q) {
                    SurfaceHit h;
                    lights.sample(0, q, ls);
                    const float far = std::isfinite(ls.distance) ? ls.distance * 0.9999f : 1e30f;
                    return !tracer.nearestHit(q + glm::vec3(0, 1e-4f, 0), ls.toLight, 1e-4f, far, 0,
                                              h);
                };
                const bool v = visible(p);
                bool edge = false;
                for (float dx : {-0.08f, 0.08f})
                    for (float dz : {-0.08f, 0.08f})
                        edge = edge || visible(p + glm::vec3(dx, 0, dz)) != v;
                if (edge) continue;
                EXPECT_NEAR(maps.visibility(0, p), v ? 1.0f : 0.0f, 1e-6f)
                    << light << " at " << x << "," << z;
                ++checked;
            }
        EXPECT_GT(checked, 500) << light;
    }
}

TEST(ShadowMaps, LightsWithoutShadowsAreAlwaysVisible) {
    const Scene scene = sceneWith(R"({"type": "point", "position": [0, 4, 0], "shadows": false})");
    const auto geometry = buildWorldGeometry(scene);
    const RayTracer tracer(geometry);
    const ShadowMaps maps(scene, geometry, tracer, 64, 0.005f, 1);
    EXPECT_EQ(maps.visibility(0, glm::vec3(0, 0, 0)), 1.0f); // under the box
    EXPECT_EQ(maps.texelCount(), 0u);
}

} // namespace
} // namespace render
