// Instant radiosity: a VPL on a facing plane against the point-light formula, the white furnace
// (a point light at the centre of a closed sphere, where one bounce is known in closed form)
// with the clamp's energy loss against its prediction, the path-traced reference in the same
// furnace, the determinism of the VPL set, and a directional light's VPLs on a plane.
#include "brdf.h"
#include "lights.h"
#include "ray_tracer.h"
#include "render.h"
#include "vpl.h"
#include "world_geometry.h"

#include <deep/flat_image.h>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

TEST(Vpl, OnAFacingPlaneIsAPointLightTimesTheEmitterCosine) {
    // A VPL 2 units above the plane z = 0, facing down, against a point light of intensity
    // power / pi at the same place: equal straight below, times cos at the emitter elsewhere.
    const Vpl vpl{glm::vec3(0.5f, -0.25f, 2.0f), glm::vec3(0, 0, -1), glm::vec3(3.0f, 1.5f, 0.3f)};
    Scene scene;
    Light point;
    point.position = glm::dvec3(vpl.position);
    point.color = glm::dvec3(vpl.power / kPi);
    point.intensity = 1;
    scene.lights.push_back(point);
    const LightSet lights(scene);
    const glm::vec3 n(0, 0, 1);
    for (const glm::vec3 x :
         {glm::vec3(0.5f, -0.25f, 0), glm::vec3(1.5f, 0.75f, 0), glm::vec3(-2.0f, 3.0f, 0)}) {
        LightSample ls;
        ASSERT_TRUE(lights.sample(0, x, ls));
        const float cosEmitter = -glm::dot(vpl.normal, ls.toLight);
        const glm::vec3 expected = ls.radiance * glm::dot(n, ls.toLight) * cosEmitter;
        glm::vec3 l;
        float distance = 0;
        const glm::vec3 e = vplIrradiance(vpl, x, n, 0.1f, l, distance);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(e[c], expected[c], 1e-6f + 1e-5f * expected[c]);
        EXPECT_NEAR(distance, ls.distance, 1e-5f);
    }
    // Behind the emitter and behind the receiver: nothing. Within the clamp: d^2 -> clamp^2.
    glm::vec3 l;
    float d = 0;
    EXPECT_EQ(vplIrradiance(vpl, glm::vec3(0, 0, 3), glm::vec3(0, 0, -1), 0, l, d), glm::vec3(0));
    EXPECT_EQ(vplIrradiance(vpl, glm::vec3(0.5f, -0.25f, 0), -n, 0, l, d), glm::vec3(0));
    const glm::vec3 x(0.5f, -0.25f, 1.9f);
    EXPECT_NEAR(vplIrradiance(vpl, x, n, 0.5f, l, d).x, 3.0f / (kPi * 0.25f), 1e-4f);
}

// The inside of a closed sphere of radius 1, albedo 0.5, a point light of intensity 4 at its
// centre, the camera there too. Direct irradiance is E0 = 4 everywhere; any two points see each
// other with cos cos / d^2 = 1/4, so N VPLs of power 4 pi E0 rho / N light every point with
// rho E0 (one bounce): the exact one-bounce radiance is that irradiance, uniform, reflected.
struct Furnace {
    Scene scene;
    RenderOptions options;
    Furnace() {
        scene.camera.width = scene.camera.height = 8;
        scene.camera.position = glm::dvec3(0);
        scene.camera.lookAt = glm::dvec3(0, 0, -1);
        scene.camera.horizontalFovDegrees = 10;
        Object sphere;
        sphere.shape.kind = ShapeKind::Sphere;
        sphere.material.color = glm::dvec3(0.5);
        sphere.material.roughness = 1;
        scene.objects.push_back(sphere);
        Light l;
        l.position = glm::dvec3(0);
        l.intensity = 4;
        scene.lights.push_back(l);
        scene.indirect.vplPaths = 256;
        options.samplesPerPixel = 1;
    }
    double meanRed(IndirectMethod m) {
        options.shading.indirect = m;
        const deep::FlatImage image = renderFlat(scene, options);
        double sum = 0;
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) sum += image.at(0, x, y);
        return sum / 64;
    }
    // Expected ratio of one bounce to direct light (both lobes) at normal view (nv ~ 1 in the
    // 10 degree view).
    static double expectedRatio() {
        SurfaceParameters s;
        s.baseColor = glm::vec3(0.5f);
        s.roughness = 1;
        const glm::vec3 n(0, 0, 1);
        const float direct = evaluateBrdf(s, n, n, n).x * 4;
        const float bounce = environmentReflectance(s, 1).diffuse.x * 0.5f * 4 / kPi;
        return double(bounce / direct);
    }
};

TEST(Vpl, WhiteFurnaceOneBounceConservesEnergy) {
    Furnace f;
    const double direct = f.meanRed(IndirectMethod::Off);
    const double withVpls = f.meanRed(IndirectMethod::Vpl);
    const double ratio = (withVpls - direct) / direct, expected = Furnace::expectedRatio();
    std::printf("furnace: one bounce / direct %.5f, expected %.5f\n", ratio, expected);
    // The clamp (0.1) removes dmin^2 / (8 R^2) = 0.125% on average; the rest is float rounding
    // and the VPLs' offset from the surface.
    EXPECT_NEAR(ratio / expected, 1 - 0.00125, 0.003);
}

TEST(Vpl, ShadowMapsAVplSeeTheFurnaceNearlyOpen) {
    // The inside of a sphere is visible from everywhere on it, but each VPL sees its neighbours
    // at grazing angles, where a map's depth changes fast across a texel: the bias decides how
    // much self-shadowing remains. Measured (one bounce over the closed form): res 32 bias 0.005
    // 0.630; res 64 bias 0.05 (the defaults) 0.985; res 128 bias 0.1 0.9996.
    Furnace f;
    f.options.shading.vplShadows = ShadowMethod::Map;
    const double direct = f.meanRed(IndirectMethod::Off);
    auto ratio = [&](int res, float bias) {
        f.options.shading.vplShadowMapResolution = res;
        f.options.shading.vplShadowBias = bias;
        return (f.meanRed(IndirectMethod::Vpl) - direct) / direct / Furnace::expectedRatio();
    };
    EXPECT_NEAR(ratio(64, 0.05f), 0.985, 0.01);
    EXPECT_NEAR(ratio(128, 0.1f), 1.0, 0.003);
    EXPECT_LT(ratio(32, 0.005f), 0.7);
}

TEST(Vpl, ClampEnergyLossMatchesItsPrediction) {
    // With clamp distance c every VPL within c of the point gives d^2 / c^2 of its due: on the
    // sphere (uniform VPL density) the mean loss is c^2 / (8 R^2).
    Furnace f;
    f.scene.indirect.vplPaths = 4096;
    const double direct = f.meanRed(IndirectMethod::Off);
    const double expected = Furnace::expectedRatio();
    for (double c : {0.3, 0.6}) {
        f.scene.indirect.clampDistance = c;
        const double ratio = (f.meanRed(IndirectMethod::Vpl) - direct) / direct;
        const double loss = 1 - ratio / expected;
        std::printf("clamp %.1f: energy loss %.4f, predicted %.4f\n", c, loss, c * c / 8);
        EXPECT_NEAR(loss, c * c / 8, 0.25 * c * c / 8 + 0.002) << c;
    }
}

TEST(Vpl, CompensationReturnsWhatTheClampRemoves) {
    // Clamp 0.6 removes 4.5% on the sphere; 64 short rays a point return it to float rounding
    // and their own noise.
    Furnace f;
    f.scene.indirect.vplPaths = 4096;
    f.scene.indirect.clampDistance = 0.6;
    f.options.shading.vplCompensationRays = 64;
    const double direct = f.meanRed(IndirectMethod::Off);
    const double ratio = (f.meanRed(IndirectMethod::Vpl) - direct) / direct;
    std::printf("clamp 0.6 compensated: one bounce / direct %.5f of the closed form\n",
                ratio / Furnace::expectedRatio());
    EXPECT_NEAR(ratio / Furnace::expectedRatio(), 1.0, 0.005);
}

TEST(Vpl, PathTracedReferenceMatchesTheFurnace) {
    Furnace f;
    f.options.shading.indirectSamples = 64;
    const double direct = f.meanRed(IndirectMethod::Off);
    const double ratio = (f.meanRed(IndirectMethod::PathTraced) - direct) / direct;
    // Every hit reflects the same radiance: only float rounding remains.
    EXPECT_NEAR(ratio / Furnace::expectedRatio(), 1.0, 1e-3);
}

TEST(Vpl, SetDependsOnlyOnTheSceneAndTheSeed) {
    Furnace f;
    const std::vector<ObjectGeometry> geometry = buildWorldGeometry(f.scene);
    const RayTracer tracer(geometry);
    const LightSet lights(f.scene);
    const std::vector<Vpl> a = traceVpls(f.scene, lights, tracer, f.scene.indirect, 7);
    const std::vector<Vpl> b = traceVpls(f.scene, lights, tracer, f.scene.indirect, 7);
    const std::vector<Vpl> c = traceVpls(f.scene, lights, tracer, f.scene.indirect, 8);
    ASSERT_EQ(a.size(), 256u);
    ASSERT_EQ(b.size(), a.size());
    bool differs = false;
    glm::vec3 power(0);
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].position, b[i].position);
        EXPECT_EQ(a[i].power, b[i].power);
        differs = differs || a[i].position != c[i].position;
        power += a[i].power;
        EXPECT_NEAR(glm::length(a[i].position), 1.0f, 1e-3f); // on the sphere, nudged inwards
    }
    EXPECT_TRUE(differs);
    // Total power: the light's 4 pi * 4 W times the albedo 0.5.
    EXPECT_NEAR(power.x, 4 * kPi * 4 * 0.5f, 1e-3f * power.x);
}

// A white 2 x 3 quad in z = 0 facing +Z under a directional light of irradiance E at 30 degrees
// from its normal: the VPLs lie on the quad, face the light's side and carry in total what the
// quad reflects, albedo * E cos 30 * 6.
struct LitPlane {
    Scene scene;
    LitPlane() {
        Object quad;
        quad.shape.kind = ShapeKind::Quad;
        quad.shape.size = glm::dvec3(2, 3, 1);
        quad.material.color = glm::dvec3(0.8);
        quad.material.roughness = 1;
        scene.objects.push_back(quad);
        Light sun;
        sun.kind = LightKind::Directional;
        sun.direction = glm::dvec3(std::sin(glm::radians(30.0)), 0, -std::cos(glm::radians(30.0)));
        sun.intensity = 3;
        scene.lights.push_back(sun);
        scene.indirect.vplPaths = 4096;
    }
    static double reflectedPower() { return 0.8 * 3 * std::cos(glm::radians(30.0)) * 6; }
};

TEST(Vpl, DirectionalLightLeavesThePlanesReflectedPower) {
    LitPlane p;
    const std::vector<ObjectGeometry> geometry = buildWorldGeometry(p.scene);
    const RayTracer tracer(geometry);
    const LightSet lights(p.scene);
    for (std::uint32_t seed : {1u, 2u, 3u}) {
        const std::vector<Vpl> vpls = traceVpls(p.scene, lights, tracer, p.scene.indirect, seed);
        // The bounding sphere's disk has area pi (1 + 2.25); the quad's shadow on it is 6 cos 30,
        // 0.509 of it.
        ASSERT_GT(vpls.size(), 2000u);
        ASSERT_LT(vpls.size(), 2200u);
        glm::dvec3 power(0);
        for (const Vpl& v : vpls) {
            EXPECT_NEAR(v.position.z, 0.0f, 1e-3f);
            EXPECT_LE(std::abs(v.position.x), 1.0f);
            EXPECT_LE(std::abs(v.position.y), 1.5f);
            EXPECT_EQ(v.normal, glm::vec3(0, 0, 1));
            power += glm::dvec3(v.power);
        }
        // Only the paths near the quad's outline make an error: measured 0.9974 to 1.0017 for
        // these seeds, 0.993 to 1.0065 over seeds 1 to 40 (up to 1.024 with the angle jittered
        // rather than stratified).
        std::printf("sun on a plane, seed %u: %zu VPLs, power / reflected %.5f\n", seed,
                    vpls.size(), power.x / LitPlane::reflectedPower());
        EXPECT_NEAR(power.x / LitPlane::reflectedPower(), 1.0, 0.01) << "seed " << seed;
        EXPECT_EQ(power.x, power.y);
    }
}

TEST(Vpl, DirectionalLightOverNoGeometryLeavesNone) {
    // Without geometry there is no bounding sphere, and no path.
    LitPlane p;
    p.scene.objects.clear();
    const std::vector<ObjectGeometry> none = buildWorldGeometry(p.scene);
    const RayTracer empty(none);
    EXPECT_TRUE(traceVpls(p.scene, LightSet(p.scene), empty, p.scene.indirect, 1).empty());
}

TEST(Vpl, DirectionalLightsBounceMatchesThePathTracedReference) {
    // A 4 x 4 floor under a sun shining straight down and a wall standing on its far edge, which
    // the sun's light only grazes: all the wall's light is the floor's bounce. The camera sees
    // the wall alone; VPLs against one bounce path traced, their mean over the frame.
    Scene scene;
    scene.camera.width = scene.camera.height = 8;
    scene.camera.position = glm::dvec3(0, 1.5, 4);
    scene.camera.lookAt = glm::dvec3(0, 1.5, -2);
    scene.camera.horizontalFovDegrees = 20;
    Object floor;
    floor.shape.kind = ShapeKind::Quad;
    floor.shape.size = glm::dvec3(4, 4, 1);
    floor.material.color = glm::dvec3(0.8);
    floor.material.roughness = 1;
    floor.openTransform = floor.closeTransform =
        glm::rotate(glm::dmat4(1.0), glm::radians(-90.0), glm::dvec3(1, 0, 0));
    Object wall = floor;
    wall.shape.size = glm::dvec3(4, 3, 1);
    wall.openTransform = wall.closeTransform =
        glm::translate(glm::dmat4(1.0), glm::dvec3(0, 1.5, -2));
    scene.objects = {floor, wall};
    Light sun;
    sun.kind = LightKind::Directional;
    sun.direction = glm::dvec3(0, -1, 0);
    sun.intensity = 2;
    scene.lights.push_back(sun);
    scene.indirect.vplPaths = 4096;
    RenderOptions options;
    options.samplesPerPixel = 1;
    auto mean = [&](IndirectMethod m) {
        options.shading.indirect = m;
        const deep::FlatImage image = renderFlat(scene, options);
        double sum = 0;
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) sum += image.at(0, x, y);
        return sum / 64;
    };
    options.shading.indirectSamples = 1024;
    const double off = mean(IndirectMethod::Off), vpl = mean(IndirectMethod::Vpl),
                 path = mean(IndirectMethod::PathTraced);
    std::printf("sun on a floor, the wall's bounce: VPLs %.5f, path traced %.5f, off %.5f\n", vpl,
                path, off);
    EXPECT_LT(off, 1e-6 * path);
    EXPECT_GT(path, 0.01);
    EXPECT_NEAR(vpl / path, 1.0, 0.01); // measured 0.9995
}

} // namespace
} // namespace render
