// Single scattering in homogeneous media: closed-form cases, the three methods against each
// other, segment cuts, energy, extreme densities, and the segments through libdeep's flatten.
#include "volume.h"

#include "one_pixel.h"
#include "ray_tracer.h"
#include "scene_json.h"
#include "volume_shadows.h"
#include "world_geometry.h"

#include "deep/error.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>

namespace render {
namespace {

constexpr double kPi = 3.14159265358979323846;

double hg(double g, double c) {
    return (1 - g * g) / (4 * kPi * std::pow(1 + g * g - 2 * g * c, 1.5));
}

Medium fogBox(glm::dvec3 scattering, glm::dvec3 absorption, double g = 0, double size = 2) {
    Medium m;
    m.shape = ShapeKind::Box;
    m.size = glm::dvec3(size);
    m.scattering = scattering;
    m.absorption = absorption;
    m.g = g;
    return m;
}

// A scene (objects and lights from JSON, media added) with its tracer and lights.
struct FogScene {
    Scene scene;
    std::vector<ObjectGeometry> geometry;
    std::unique_ptr<RayTracer> tracer;
    std::unique_ptr<LightSet> lights;
    FogScene(const std::string& json, std::vector<Medium> media) {
        std::string text = json;
        if (text.find("\"objects\"") == std::string::npos) // the format wants objects
            text.insert(1, std::string(text.size() > 2 ? "\"objects\": []," : "\"objects\": []"));
        scene = parseScene(text, std::string(DEEP_SOURCE_DIR) + "/samples/scenes/test.json");
        scene.media = std::move(media);
        geometry = buildWorldGeometry(scene);
        tracer = std::make_unique<RayTracer>(geometry);
        lights = std::make_unique<LightSet>(scene);
    }
    std::vector<VolumeSegment> run(VolumeMethod method, int steps, glm::vec3 o, glm::vec3 d,
                                   std::vector<float> cuts = {}, float tNear = 0,
                                   float tFar = 1e30f) const {
        VolumeOptions opt;
        opt.method = method;
        opt.steps = steps;
        const VolumeIntegrator vi(scene, *lights, *tracer, opt);
        std::vector<VolumeSegment> out;
        vi.integrate(o, d, tNear, tFar, 0.0f, cuts, out);
        return out;
    }
};

// Front-to-back composite of the segments as flatten does it (one alpha; with the chromatic
// excess folded into the colours that is the exact per-channel integral), and the product of
// the exact per-channel transmittances.
struct Composite {
    glm::dvec3 color{0}, transmittance{1};
};
Composite composite(const std::vector<VolumeSegment>& segs) {
    Composite c;
    double t = 1;
    for (const VolumeSegment& s : segs) {
        c.color += t * glm::dvec3(s.color);
        t *= 1.0 - s.alpha;
        c.transmittance *= glm::dvec3(s.transmittance);
    }
    return c;
}

void expectNear3(const glm::dvec3& a, const glm::dvec3& b, double rel, const std::string& what) {
    for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(a[k], b[k], rel * std::max(1e-12, std::abs(b[k]))) << what << " channel " << k;
}

const VolumeMethod kMethods[] = {VolumeMethod::RayMarch, VolumeMethod::Hybrid,
                                 VolumeMethod::Analytic};
const char* name(VolumeMethod m) {
    return m == VolumeMethod::RayMarch ? "march"
           : m == VolumeMethod::Hybrid ? "hybrid"
                                       : "analytic";
}

TEST(Volume, WithoutLightsColorIsZeroAndTransmittanceIsBeerLambert) {
    const glm::dvec3 ss(0.3, 0.5, 0.7), sa(0.1, 0.0, 0.2);
    const FogScene s("{}", {fogBox(ss, sa)});
    for (VolumeMethod m : kMethods) {
        // A unit direction and one of length 2 (the ray parameter then halves).
        for (float len : {1.0f, 2.0f}) {
            const auto segs = s.run(m, 50, {0, 0, 5}, {0, 0, -len});
            ASSERT_FALSE(segs.empty());
            EXPECT_FLOAT_EQ(segs.front().tFront, 4 / len);
            EXPECT_FLOAT_EQ(segs.back().tBack, 6 / len);
            const Composite c = composite(segs);
            expectNear3(c.color, glm::dvec3(0), 0, name(m));
            const glm::dvec3 t = glm::exp(-(ss + sa) * 2.0);
            expectNear3(c.transmittance, t, 1e-5, name(m));
            double alphaT = 1;
            for (const auto& seg : segs) alphaT *= 1 - seg.alpha;
            // alpha is the most transparent channel's; the others' excess is in `behind`
            EXPECT_NEAR(alphaT, t.x, 1e-5) << name(m); // sigma_t = (0.4, 0.5, 0.9)
            expectNear3(glm::dvec3(segs.back().behind) * alphaT, t, 1e-5, name(m));
        }
    }
}

TEST(Volume, DirectionalLightsInAnUnshadowedSlabMatchTheClosedForm) {
    // Ray down -Z through the box [-1, 1]^3. Light A travels -Z (towards the camera's far side:
    // back-scattering, cos = -1), its path through the fog grows with the depth s: the integral
    // is sigma_s p(-1) E (1 - exp(-4 sigma)) / (2 sigma). Light B travels -Y (cos = 0), one unit
    // of fog above every point: sigma_s p(0) E exp(-sigma) (1 - exp(-2 sigma)) / sigma.
    const glm::dvec3 ss(0.2, 0.4, 0.8), sa(0.05, 0.1, 0.0);
    const double g = 0.3;
    const FogScene s(R"({"lights": [
        {"type": "directional", "direction": [0, 0, -1], "intensity": 2, "color": [1, 0.5, 0.25]},
        {"type": "directional", "direction": [0, -1, 0], "intensity": 3}]})",
                     {fogBox(ss, sa, g)});
    const glm::dvec3 st = ss + sa, ea = 2.0 * glm::dvec3(1, 0.5, 0.25), eb(3.0);
    const glm::dvec3 expected =
        ss * hg(g, -1) * ea * (1.0 - glm::exp(-4.0 * st)) / (2.0 * st) +
        ss * hg(g, 0) * eb * glm::exp(-st) * (1.0 - glm::exp(-2.0 * st)) / st;
    for (VolumeMethod m : kMethods) {
        const Composite c = composite(s.run(m, 2000, {0, 0, 5}, {0, 0, -1}));
        expectNear3(c.color, expected, m == VolumeMethod::RayMarch ? 1e-5 : 1e-5, name(m));
    }
}

TEST(Volume, APointLightWithoutExtinctionGivesTheAirlightClosedForm) {
    // Isotropic, (almost) no extinction: sigma_s I / (4 pi) * integral ds / (h^2 + s^2) over the
    // ray, h = 0.5 the closest approach at the box's centre: (2 / h) atan(1 / h).
    const double ss = 1e-6, intensity = 3, h = 0.5;
    const FogScene s(R"({"lights": [{"type": "point", "position": [0, 0.5, 0], "intensity": 3}]})",
                     {fogBox(glm::dvec3(ss), glm::dvec3(0))});
    const double expected = ss * intensity / (4 * kPi) * (2 / h) * std::atan(1 / h);
    for (VolumeMethod m : kMethods) {
        const double c = composite(s.run(m, 4000, {0, 0, 5}, {0, 0, -1})).color.x;
        EXPECT_NEAR(c, expected, (m == VolumeMethod::RayMarch ? 1e-5 : 1e-5) * expected) << name(m);
    }
    // the equiangular variable makes this integrand constant: one Gauss-Legendre node is exact
    VolumeOptions one;
    one.quadratureOrder = 1;
    const VolumeIntegrator vi(s.scene, *s.lights, *s.tracer, one);
    std::vector<VolumeSegment> out;
    vi.integrate({0, 0, 5}, {0, 0, -1}, 0, 1e30f, 0, {}, out);
    EXPECT_NEAR(composite(out).color.x, expected, 1e-5 * expected);
}

// A light from above; a quad at y = 2 covers x < 0 so the ray along +X at y = 0 is in shadow
// for its first half through the fog.
const char* kHalfShadow = R"({"lights": [{"type": "directional", "direction": [0, -1, 0]}],
    "objects": [{"type": "quad", "size": [6, 6], "transform": {"rotate": [90, 0, 0],
                 "translate": [-3, 2, 0]}}]})";

TEST(Volume, AShadowHalfCoveringTheRayLeavesTheLitFraction) {
    const glm::dvec3 ss(0.5), sa(0.25);
    const FogScene s(kHalfShadow, {fogBox(ss, sa)});
    const double st = 0.75;
    // lit from distance 1 to 2 inside, one unit of fog above each point
    const double lit = ss.x * hg(0, 0) * std::exp(-st) * (std::exp(-st) - std::exp(-2 * st)) / st;
    for (VolumeMethod m : kMethods) {
        const auto segs = s.run(m, 1000, {-5, 0, 0}, {1, 0, 0});
        const Composite c = composite(segs);
        // ray marching: the midpoint rule is exact here except at the shadow edge (aligned with
        // a step boundary for 1000 steps over 2 units)
        expectNear3(c.color, glm::dvec3(lit), 1e-4, name(m));
    }
    // The unshadowed ray for comparison: the lit fraction is the closed form ratio.
    const FogScene open(R"({"lights": [{"type": "directional", "direction": [0, -1, 0]}]})",
                        {fogBox(ss, sa)});
    const double full = ss.x * hg(0, 0) * std::exp(-st) * (1 - std::exp(-2 * st)) / st;
    EXPECT_NEAR(composite(open.run(VolumeMethod::Analytic, 1, {-5, 0, 0}, {1, 0, 0})).color.x, full,
                1e-6);
}

TEST(Volume, SegmentsAreCutAtSurfacesAndShadowBoundaries) {
    const FogScene s(kHalfShadow, {fogBox(glm::dvec3(0.5), glm::dvec3(0.25))});
    const std::vector<float> cuts = {1.0f, 4.5f, 5.6f, 9.0f}; // two inside the fog
    for (VolumeMethod m : kMethods) {
        const auto segs = s.run(m, 100, {-5, 0, 0}, {1, 0, 0}, cuts);
        ASSERT_GE(segs.size(), 3u) << name(m);
        EXPECT_FLOAT_EQ(segs.front().tFront, 4.0f);
        EXPECT_FLOAT_EQ(segs.back().tBack, 6.0f);
        std::vector<float> bounds;
        for (std::size_t i = 0; i < segs.size(); ++i) {
            EXPECT_GT(segs[i].tBack, segs[i].tFront);
            if (i > 0) EXPECT_EQ(segs[i].tFront, segs[i - 1].tBack) << name(m); // contiguous
            bounds.push_back(segs[i].tBack);
        }
        auto has = [&](float t, float tol) {
            for (float b : bounds)
                if (std::abs(b - t) <= tol) return true;
            return false;
        };
        EXPECT_TRUE(has(4.5f, 0)) << name(m);
        EXPECT_TRUE(has(5.6f, 0)) << name(m);
        if (m == VolumeMethod::RayMarch) {
            EXPECT_EQ(segs.size(), 3u); // one per surface-cut interval
        } else {
            // the shadow volume of the quad ends exactly at x = 0
            EXPECT_TRUE(has(5.0f, 1e-5f)) << "shadow edge at t = 5, " << name(m);
            EXPECT_EQ(segs.size(), 4u);
        }
        // the shadowed part sends nothing
        for (const auto& seg : segs)
            if (seg.tBack <= 4.99f) EXPECT_EQ(seg.color, glm::vec3(0)) << name(m);
    }
}

// A spot with the gobo, a point light, a sphere and a box casting shadows through a fog box.
const char* kSpotScene = R"({"lights": [
    {"type": "spot", "position": [0.5, 4, 0.5], "look_at": [0, 0, 0], "cone_angle": 25, "falloff": 5,
     "intensity": 30, "texture": "../textures/gobo.png"},
    {"type": "point", "position": [-1.5, 1.0, 1.0], "intensity": 2, "color": [1, 0.8, 0.6]}],
    "objects": [
      {"type": "sphere", "radius": 0.4, "transform": {"translate": [0.2, 1.6, 0.1]}},
      {"type": "box", "size": [0.6, 0.6, 0.6], "transform": {"rotate": [0, 30, 0], "translate": [-0.8, 0.3, -0.2]}},
      {"type": "quad", "size": [0.8, 0.8], "material": {"opacity": 0.5},
       "transform": {"rotate": [90, 0, 0], "translate": [0.9, 2.2, -0.6]}}]})";

std::vector<glm::vec3> cameraDirections() {
    std::vector<glm::vec3> dirs;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 4; ++j)
            dirs.push_back(glm::normalize(glm::vec3(-0.9f + 0.36f * i, -0.7f + 0.45f * j, -5.0f)) *
                           1.3f); // not unit: the parameter is not the distance
    return dirs;
}

TEST(Volume, ShadowVolumesAgreeWithShadowRays) {
    // Every occluder kind (sphere, box, translucent quad, disk, a moving box) and both light
    // kinds: along many rays, the product of the transmittances of the shadow intervals holding
    // a point equals what a shadow ray from the point measures, away from the boundaries.
    const FogScene s(R"({"objects": [
        {"type": "sphere", "radius": 0.4, "transform": {"translate": [0.2, 1.6, 0.1]}},
        {"type": "box", "size": 0.6, "transform": {"rotate": [10, 30, 0], "translate": [-0.8, 0.3, -0.2]}},
        {"type": "quad", "size": [0.8, 0.8], "material": {"opacity": 0.5},
         "transform": {"rotate": [90, 0, 0], "translate": [0.9, 2.2, -0.6]}},
        {"type": "disk", "radius": 0.3, "transform": {"rotate": [60, 0, 0], "translate": [-0.2, 1.2, 0.8]}},
        {"type": "box", "size": 0.3, "transform": {"translate": [0.6, 0.8, 0.6]},
         "motion": {"translate": [0.9, 1.0, 0.2]}}]})",
                     {});
    const ShadowVolumes volumes(s.scene, s.geometry);
    std::vector<ShadowLight> lights(2);
    lights[0].position = {0.5f, 4.0f, 0.5f};
    lights[1].directional = true;
    lights[1].travel = glm::normalize(glm::vec3(0.3f, -1.0f, -0.2f));
    int checked = 0, disagree = 0, shadowed = 0;
    std::vector<ShadowInterval> iv;
    std::vector<SurfaceHit> hits;
    for (const ShadowLight& l : lights)
        for (float time : {0.0f, 0.6f})
            for (const glm::vec3& dir : cameraDirections()) {
                const glm::vec3 o(0.1f, 0.9f, 5.0f);
                iv.clear();
                volumes.intervals(l, o, dir, 0.0f, 8.0f, time, iv);
                for (int k = 0; k < 400; ++k) {
                    const float t = 8.0f * (k + 0.5f) / 400;
                    double v = 1;
                    bool nearEdge = false;
                    for (const auto& i : iv) {
                        if (i.t0 <= t && t <= i.t1) v *= i.transmittance;
                        nearEdge =
                            nearEdge || std::min(std::abs(t - i.t0), std::abs(t - i.t1)) < 1e-3f;
                    }
                    if (nearEdge) continue;
                    const glm::vec3 p = o + dir * t;
                    const glm::vec3 toLight =
                        l.directional ? -l.travel : glm::normalize(l.position - p);
                    const float far =
                        l.directional ? 1e30f : glm::length(l.position - p) * (1 - 1e-4f);
                    s.tracer->allHits(p, toLight, 1e-4f, far, time, 64, hits);
                    double ray = 1;
                    for (const auto& h : hits)
                        ray *= 1.0 - s.scene.objects[std::size_t(h.object)].material.opacity;
                    ++checked;
                    shadowed += ray < 1;
                    if (std::abs(ray - v) > 1e-6) ++disagree;
                }
            }
    EXPECT_GT(shadowed, 200) << "the rays must meet shadows";
    EXPECT_LE(disagree, checked / 2000) << checked << " points checked"; // grazing edges only
}

TEST(Volume, TheThreeMethodsConvergeToOneValue) {
    Medium fog = fogBox(glm::dvec3(0.25, 0.3, 0.35), glm::dvec3(0.05), 0.4, 3.0);
    fog.transform = glm::dmat4(1.0);
    const FogScene s(kSpotScene, {fog});
    const glm::vec3 eye(0.1f, 0.2f, 6.0f);
    double sumRef = 0, errAnalytic = 0, errHybrid = 0, errMarch = 0;
    for (const glm::vec3& d : cameraDirections()) {
        const Composite ref = composite(s.run(VolumeMethod::RayMarch, 20000, eye, d));
        const Composite an = composite(s.run(VolumeMethod::Analytic, 100, eye, d));
        const Composite hy = composite(s.run(VolumeMethod::Hybrid, 2000, eye, d));
        const Composite ma = composite(s.run(VolumeMethod::RayMarch, 2000, eye, d));
        for (int k = 0; k < 3; ++k) {
            sumRef += ref.color[k];
            errAnalytic += std::abs(an.color[k] - ref.color[k]);
            errHybrid += std::abs(hy.color[k] - ref.color[k]);
            errMarch += std::abs(ma.color[k] - ref.color[k]);
            EXPECT_NEAR(an.transmittance[k], ref.transmittance[k], 1e-5);
        }
    }
    ASSERT_GT(sumRef, 0);
    // Relative mean absolute error over the rays and channels. Marching converges as 1/N (the
    // shadow and gobo edges): measured 1.2e-5 for analytic and hybrid against 20000 steps (about
    // the reference's own error), 8.7e-5 for 2000 steps.
    EXPECT_LT(errAnalytic / sumRef, 4e-5);
    EXPECT_LT(errHybrid / sumRef, 4e-5);
    EXPECT_LT(errMarch / sumRef, 2.5e-4);
    EXPECT_GT(errMarch, 2 * errAnalytic);
}

TEST(Volume, LargeMeshesFallBackToSampledVisibilityInsideTheirBoundingShadow) {
    // With a limit of 1 triangle every mesh is inexact: the analytic method samples visibility
    // with shadow rays (and bisection) inside the bounding boxes' shadows, and must still agree.
    Medium fog = fogBox(glm::dvec3(0.25, 0.3, 0.35), glm::dvec3(0.05), 0.4, 3.0);
    const FogScene s(kSpotScene, {fog});
    VolumeOptions exact, sampled;
    sampled.maxShadowTriangles = 1;
    sampled.coarseSteps = 64;
    const VolumeIntegrator a(s.scene, *s.lights, *s.tracer, exact);
    const VolumeIntegrator b(s.scene, *s.lights, *s.tracer, sampled);
    VolumeStats statsA, statsB;
    double sum = 0, err = 0;
    std::vector<VolumeSegment> sa, sb;
    for (const glm::vec3& d : cameraDirections()) {
        a.integrate({0.1f, 0.2f, 6.0f}, d, 0, 1e30f, 0, {}, sa, &statsA);
        b.integrate({0.1f, 0.2f, 6.0f}, d, 0, 1e30f, 0, {}, sb, &statsB);
        sum += composite(sa).color.x;
        err += std::abs(composite(sa).color.x - composite(sb).color.x);
    }
    EXPECT_EQ(statsA.shadowRays, 0u);
    EXPECT_GT(statsB.shadowRays, 100u);
    EXPECT_LT(err / sum, 2e-3); // shadows thinner than the coarse spacing can be missed
}

TEST(Volume, AnalyticTextureCellsSitWhereTheLightSetSamplesTheImage) {
    // No shadow casters: the analytic lit-interval integral alone against fine marching, through
    // the gobo's edges (the texture cells must sit where LightSet samples the image).
    const FogScene s(
        R"({"lights": [{"type": "spot", "position": [0.3, 3, 0.2], "look_at": [0, 0, 0],
        "cone_angle": 30, "falloff": 0, "intensity": 10, "texture": "../textures/gobo.png"}]})",
        {fogBox(glm::dvec3(0.3), glm::dvec3(0.0), 0.0, 3.0)});
    for (float y : {-0.5f, 0.0f, 0.7f}) {
        const glm::vec3 d = glm::normalize(glm::vec3(1.0f, 0.05f, 0.1f));
        const glm::vec3 o(-3.0f, y, -0.1f);
        const double ref = composite(s.run(VolumeMethod::RayMarch, 40000, o, d)).color.x;
        const double an = composite(s.run(VolumeMethod::Analytic, 1, o, d)).color.x;
        ASSERT_GT(ref, 0);
        EXPECT_NEAR(an, ref, 1e-4 * ref) << y;
    }
}

TEST(Volume, EnergyIsNeverCreated) {
    // Albedo 1, a directional light of irradiance E: each point scatters at most
    // sigma_s * p_max * E, so the ray gets at most E p_max (1 - T); and absorption only removes.
    for (double g : {-0.6, 0.0, 0.8}) {
        const double pMax = hg(g, g >= 0 ? 1 : -1);
        double previous = HUGE_VAL;
        for (double absorption : {0.0, 0.2, 1.0}) {
            const FogScene s(
                R"({"lights": [{"type": "directional", "direction": [0.3, -1, -0.4]}]})",
                {fogBox(glm::dvec3(0.7), glm::dvec3(absorption), g)});
            for (VolumeMethod m : kMethods) {
                const auto segs = s.run(m, 200, {0.2f, 0.1f, 5}, {0, 0, -1});
                const Composite c = composite(segs);
                EXPECT_GT(c.color.x, 0);
                EXPECT_LE(c.color.x, pMax * (1 - c.transmittance.x) * (0.7 / (0.7 + absorption)));
                for (const auto& seg : segs) EXPECT_TRUE(seg.alpha >= 0 && seg.alpha <= 1);
                if (m == VolumeMethod::Analytic) {
                    EXPECT_LT(c.color.x, previous);
                    previous = c.color.x;
                }
            }
        }
    }
}

TEST(Volume, ExtremeDensitiesStayFinite) {
    const char* lights = R"({"lights": [{"type": "directional", "direction": [0, 0, -1]},
        {"type": "point", "position": [0, 0, 0.5]}]})";
    for (double sigma : {0.0, 1e6}) {
        const FogScene s(lights, {fogBox(glm::dvec3(sigma), glm::dvec3(0))});
        for (VolumeMethod m : kMethods) {
            const auto segs = s.run(m, 100, {0, 0.01f, 5}, {0, 0, -1}, {5.2f});
            ASSERT_FALSE(segs.empty());
            for (const auto& seg : segs) {
                for (int k = 0; k < 3; ++k) {
                    EXPECT_TRUE(std::isfinite(seg.color[k]) && seg.color[k] >= 0) << name(m);
                    EXPECT_TRUE(std::isfinite(seg.transmittance[k]));
                }
                EXPECT_TRUE(seg.alpha >= 0 && seg.alpha <= 1);
                if (sigma == 0) EXPECT_EQ(seg.color, glm::vec3(0));
                if (sigma == 0) EXPECT_EQ(seg.alpha, 0.0f);
            }
            if (sigma > 0) {
                EXPECT_EQ(segs.front().alpha, 1.0f);
                if (m == VolumeMethod::Analytic) {
                    // the directional light back-scatters from the front face: p(-1) E / 2;
                    // the point light at depth 4.5 sees the face through 0.5 of fog: nothing
                    // (2%: at sigma 1e6 a float ulp of a position near 1 is 0.06 of optical
                    // depth, which the light's path length through the fog cannot resolve)
                    EXPECT_NEAR(segs.front().color.x, hg(0, -1) / 2, 0.02 * hg(0, -1) / 2);
                }
            }
        }
    }
}

// R, G, B of one pixel holding `segs` as volume samples and an opaque surface at depth
// zSurface, flattened.
glm::dvec3 flattenRgb(const std::vector<VolumeSegment>& segs, float zSurface, glm::vec3 surface) {
    const std::array<float, 4> f =
        testing::flattenOnePixel(testing::onePixel(segs, {{zSurface, surface}}));
    return {f[0], f[1], f[2]};
}

TEST(Volume, SegmentsFlattenWithTheSurfacesBehindToTheIntegral) {
    const glm::vec3 surface(0.2f, 0.4f, 0.6f);
    // Grey fog: one alpha is exact; the surface inside the fog (a cut at 5.3) and one behind.
    {
        const FogScene s(kHalfShadow, {fogBox(glm::dvec3(0.5), glm::dvec3(0.25))});
        const auto segs = s.run(VolumeMethod::Analytic, 1, {-5, 0, 0}, {1, 0, 0}, {5.3f});
        for (float zs : {5.3f, 7.0f}) {
            std::vector<VolumeSegment> front;
            for (const auto& seg : segs)
                if (seg.tBack <= zs) front.push_back(seg);
            const Composite c = composite(front);
            const glm::dvec3 want = c.color + c.transmittance * glm::dvec3(surface);
            expectNear3(flattenRgb(segs, zs, surface), want, 2e-6, "grey");
        }
    }
    // A surface of another element lands inside a segment that was not cut there: flatten splits
    // the segment with the log law, exact for a constant source (light B of the slab test: one
    // unit of fog above every point), so the fog in front of the surface is the closed form.
    {
        const FogScene s(R"({"lights": [{"type": "directional", "direction": [0, -1, 0]}]})",
                         {fogBox(glm::dvec3(0.6), glm::dvec3(0.2))});
        const auto segs = s.run(VolumeMethod::Analytic, 1, {0, 0, 5}, {0, 0, -1});
        ASSERT_EQ(segs.size(), 1u);
        const double st = 0.8, x = 1.3; // the surface 1.3 into the fog
        const double source = 0.6 * hg(0, 0) * std::exp(-st);
        const glm::dvec3 want = glm::dvec3(source * (1 - std::exp(-st * x)) / st) +
                                std::exp(-st * x) * glm::dvec3(surface);
        expectNear3(flattenRgb(segs, 4.0f + float(x), surface), want, 1e-5, "split");
    }
    // Chromatic fog: the segments alone flatten to the exact per-channel integral (the excess
    // over the alpha is folded into the later segments); a surface behind is exact once its
    // colour takes the last segment's `behind` factor, and without it sees exp(-min tau): the
    // documented error of one alpha, checked here to be exactly that.
    {
        const glm::dvec3 st(0.9, 0.5, 0.1);
        const FogScene s(kHalfShadow, {fogBox(st, glm::dvec3(0))});
        const auto segs = s.run(VolumeMethod::Analytic, 1, {-5, 0, 0}, {1, 0, 0});
        VolumeOptions unfolded;
        unfolded.foldChromatic = false;
        const VolumeIntegrator raw(s.scene, *s.lights, *s.tracer, unfolded);
        std::vector<VolumeSegment> own;
        raw.integrate({-5, 0, 0}, {1, 0, 0}, 0, 1e30f, 0, {}, own);
        ASSERT_EQ(own.size(), segs.size());
        glm::dvec3 exact(0), t(1);
        for (const auto& seg : own) {
            exact += t * glm::dvec3(seg.color);
            t *= glm::dvec3(seg.transmittance);
        }
        expectNear3(flattenRgb(segs, 1e9f, glm::vec3(0)), exact, 2e-6, "alone");
        const glm::vec3 corrected = surface * segs.back().behind;
        expectNear3(flattenRgb(segs, 7.0f, corrected), exact + t * glm::dvec3(surface), 2e-6,
                    "corrected surface");
        const glm::dvec3 single = exact + std::exp(-2 * 0.1) * glm::dvec3(surface);
        expectNear3(flattenRgb(segs, 7.0f, surface), single, 2e-6, "single alpha");
        EXPECT_GT(single.x - (exact + t * glm::dvec3(surface)).x, 0.1); // the error is real
    }
}

TEST(Volume, SphereMediaAndOverlapsAddTheirCoefficients) {
    Medium ball;
    ball.shape = ShapeKind::Sphere;
    ball.radius = 1;
    ball.transform = glm::dmat4(1.0);
    ball.transform[3] = glm::dvec4(0.5, 0, 0, 1);
    ball.scattering = glm::dvec3(0.4), ball.absorption = glm::dvec3(0.1);
    const FogScene s("{}", {ball, fogBox(glm::dvec3(0.2), glm::dvec3(0))});
    // along y = 0, z = 0 from x = -5: box [-1, 1], sphere [-0.5, 1.5]
    const auto segs = s.run(VolumeMethod::Analytic, 1, {-5, 0, 0}, {1, 0, 0});
    ASSERT_EQ(segs.size(), 3u);
    EXPECT_FLOAT_EQ(segs[0].tFront, 4.0f);
    EXPECT_NEAR(segs[1].tFront, 4.5f, 1e-5);
    EXPECT_NEAR(segs[2].tFront, 6.0f, 1e-5);
    EXPECT_NEAR(segs[2].tBack, 6.5f, 1e-5);
    EXPECT_NEAR(composite(segs).transmittance.x, std::exp(-0.2 * 2 - 0.5 * 2), 1e-5);
    EXPECT_EQ(segs[0].medium, 1u);
    EXPECT_EQ(segs[1].medium, 0u);
}

TEST(Volume, TheDepthRatioCutsEveryRayAtTheSameDepthsAndKeepsTheIntegral) {
    // A point light above the middle of a box [-1, 1]^3 crossed along -Z from z = 5: the medium
    // spans depths 4 to 6, the light is nearest at depth 5.
    const FogScene s(R"({"lights": [{"type": "point", "position": [0, 0.5, 0], "intensity": 3}]})",
                     {fogBox(glm::dvec3(0.3), glm::dvec3(0.05))});
    VolumeOptions cut;
    cut.depthRatio = 0.1f;
    const VolumeIntegrator plain(s.scene, *s.lights, *s.tracer, VolumeOptions{});
    const VolumeIntegrator vi(s.scene, *s.lights, *s.tracer, cut);
    std::vector<VolumeSegment> whole, a, b;
    plain.integrate({0, 0, 5}, {0, 0, -1}, 0, 1e30f, 0, {}, whole);
    vi.integrate({0, 0, 5}, {0, 0, -1}, 0, 1e30f, 0, {}, a);
    vi.integrate({0.3f, -0.2f, 5}, {0, 0, -1}, 0, 1e30f, 0, {}, b);
    ASSERT_EQ(whole.size(), 1u);
    // 1.1^15 .. 1.1^18 = 4.18, 4.59, 5.05, 5.56 lie inside (4, 6)
    ASSERT_EQ(a.size(), 5u);
    ASSERT_EQ(b.size(), a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (i > 0) {
            EXPECT_EQ(a[i].tFront, a[i - 1].tBack);
            EXPECT_EQ(a[i].tFront, float(std::exp(double(14 + i) * std::log1p(double(0.1f)))));
        }
        EXPECT_EQ(a[i].tFront, b[i].tFront); // the same floats on another ray
        EXPECT_LE(a[i].tBack, a[i].tFront * 1.1f * (1 + 1e-6f));
    }
    expectNear3(composite(a).color, composite(whole).color, 2e-5, "cut against whole");
    expectNear3(composite(a).transmittance, composite(whole).transmittance, 1e-6, "transmittance");
    // The light is where it is: per unit of optical depth the piece around depth 5 (nearest the
    // light) sends several times what the first piece does; the whole sample spreads it evenly.
    auto perDepth = [](const VolumeSegment& v) { return v.color.x / v.opticalDepth.x; };
    EXPECT_GT(perDepth(a[2]), 2 * perDepth(a[0]));

    VolumeOptions bad;
    bad.depthRatio = -1;
    EXPECT_THROW(VolumeIntegrator(s.scene, *s.lights, *s.tracer, bad), deep::Error);
}

} // namespace
} // namespace render
