#include "brdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

// Monte Carlo of int f(l, v) cos(l) dl with the half vector drawn from D(h)(n.h) (the specular
// lobe's importance) mixed with cosine sampling (the diffuse lobe's), balance heuristic.
glm::vec3 albedo(const SurfaceParameters& s, float mu, int samples, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const glm::vec3 n(0, 0, 1), v(std::sqrt(1 - mu * mu), 0, mu);
    const float alpha = std::max(1e-3f, s.roughness * s.roughness);
    glm::dvec3 sum(0);
    for (int i = 0; i < samples; ++i) {
        glm::vec3 l;
        if (i % 2 == 0) {
            const glm::vec3 h = sampleGgxHalfVector(alpha, u(rng), u(rng));
            l = 2.0f * glm::dot(v, h) * h - v;
        } else {
            const float r = std::sqrt(u(rng)), phi = 2 * kPi * u(rng);
            l = glm::vec3(r * std::cos(phi), r * std::sin(phi),
                          std::sqrt(std::max(0.0f, 1 - r * r)));
        }
        if (l.z <= 0) continue;
        const glm::vec3 h = glm::normalize(l + v);
        const float pdfSpec = ggxD(h.z, alpha) * h.z / (4 * glm::dot(v, h));
        const float pdfDiff = l.z / kPi;
        const float pdf = 0.5f * (pdfSpec + pdfDiff);
        sum += glm::dvec3(evaluateBrdf(s, n, l, v) * l.z / pdf);
    }
    return glm::vec3(sum / double(samples));
}

TEST(Brdf, WideningAtZeroVarianceIsThePlainBrdf) {
    const glm::vec3 n(0, 0, 1), v = glm::normalize(glm::vec3(0.3f, 0, 1)),
                                l = glm::normalize(glm::vec3(-0.25f, 0.05f, 1));
    for (float r : {0.0f, 0.02f, 0.08f, 0.5f, 1.0f}) {
        EXPECT_EQ(widenedRoughness(r, 0.0f), r);
        EXPECT_EQ(widenedRoughness(r, -1.0f), r);
        SurfaceParameters plain;
        plain.metallic = 1, plain.roughness = r;
        SurfaceParameters widened = plain;
        widened.roughness = widenedRoughness(r, 0.0f);
        const glm::vec3 a = evaluateBrdf(plain, n, l, v), b = evaluateBrdf(widened, n, l, v);
        EXPECT_EQ(a.x, b.x);
        EXPECT_EQ(a.z, b.z);
        // The limit: a vanishing variance changes the lobe by a vanishing amount.
        if (r >= 0.08f) {
            widened.roughness = widenedRoughness(r, 1e-9f);
            const glm::vec3 c = evaluateBrdf(widened, n, l, v);
            EXPECT_NEAR(c.x, a.x, 1e-4f * a.x) << r;
        }
    }
}

TEST(Brdf, WideningAddsTheVarianceToAlphaSquared) {
    // alpha^2 = roughness^4 grows by the variance, up to 1.
    const float r = 0.08f, a2 = r * r * r * r;
    for (float var : {1e-4f, 0.01f, 0.2f}) {
        const float w = widenedRoughness(r, var);
        EXPECT_NEAR(w * w * w * w, a2 + var, 1e-6f * (1 + var)) << var;
        EXPECT_GT(w, r);
    }
    EXPECT_FLOAT_EQ(widenedRoughness(0.5f, 5.0f), 1.0f);
    // A wider lobe: lower peak, more energy off the mirror direction.
    const glm::vec3 n(0, 0, 1), v = glm::normalize(glm::vec3(0.3f, 0, 1));
    const glm::vec3 mirror = glm::vec3(-v.x, -v.y, v.z),
                    off = glm::normalize(glm::vec3(-0.3f, 0.2f, 1));
    SurfaceParameters s;
    s.metallic = 1, s.roughness = r;
    const glm::vec3 peak = evaluateBrdf(s, n, mirror, v), tail = evaluateBrdf(s, n, off, v);
    s.roughness = widenedRoughness(r, 0.01f);
    EXPECT_LT(evaluateBrdf(s, n, mirror, v).x, 0.1f * peak.x);
    EXPECT_GT(evaluateBrdf(s, n, off, v).x, tail.x);
}

TEST(Brdf, FresnelLimits) {
    const glm::vec3 f0(0.04f, 0.5f, 0.9f);
    EXPECT_EQ(fresnelSchlick(f0, 1.0f), f0);
    EXPECT_EQ(fresnelSchlick(f0, 0.0f), glm::vec3(1.0f));
    EXPECT_LT(fresnelSchlick(f0, 0.5f).x, fresnelSchlick(f0, 0.1f).x); // rises towards grazing
}

TEST(Brdf, GgxDistributionIntegratesToOneOverProjectedArea) {
    for (float alpha : {0.05f, 0.3f, 1.0f}) { // int D(h) (n.h) dh = 1
        double sum = 0;
        const int n = 200000;
        for (int i = 0; i < n; ++i) {
            const float c = (i + 0.5f) / n; // cos theta, uniform: dh = 2 pi dc
            sum += ggxD(c, alpha) * c * 2 * kPi / n;
        }
        EXPECT_NEAR(sum, 1.0, 2e-3) << alpha;
    }
}

TEST(Brdf, WhiteFurnaceVanishesWithCompensation) {
    // A white, fully reflective metal in a uniform white environment reflects all of it.
    for (float roughness : {0.05f, 0.25f, 0.5f, 0.75f, 1.0f})
        for (float mu : {0.1f, 0.3f, 0.6f, 1.0f}) {
            SurfaceParameters s;
            s.baseColor = glm::vec3(1);
            s.metallic = 1;
            s.roughness = roughness;
            const glm::vec3 e = albedo(s, mu, 400000, 7);
            EXPECT_NEAR(e.x, 1.0f, 0.015f) << "roughness " << roughness << " mu " << mu;
            EXPECT_NEAR(environmentReflectance(s, mu).specular.x, 1.0f, 0.01f);
        }
}

TEST(Brdf, WhiteDielectricFurnaceVanishesWithCompensation) {
    // White base under a dielectric coat: what the specular leaves, the diffuse layer returns.
    for (float roughness : {0.1f, 0.5f, 1.0f})
        for (float mu : {0.2f, 0.8f}) {
            SurfaceParameters s;
            s.baseColor = glm::vec3(1);
            s.roughness = roughness;
            EXPECT_NEAR(albedo(s, mu, 400000, 13).x, 1.0f, 0.02f) << roughness << " " << mu;
            const BrdfLobes env = environmentReflectance(s, mu);
            EXPECT_NEAR(env.diffuse.x + env.specular.x, 1.0f, 0.01f);
        }
}

TEST(Brdf, WhiteFurnaceWithoutCompensationLosesTheTabulatedEnergy) {
    for (float roughness : {0.05f, 0.5f, 1.0f})
        for (float mu : {0.2f, 0.7f}) {
            SurfaceParameters s;
            s.baseColor = glm::vec3(1);
            s.metallic = 1;
            s.roughness = roughness;
            s.energyCompensation = false;
            const float e = albedo(s, mu, 400000, 3).x;
            EXPECT_LE(e, 1.0f + 0.01f);
            EXPECT_NEAR(e, specularAlbedo(mu, roughness), 0.015f) << roughness << " " << mu;
        }
    EXPECT_LT(specularAlbedo(0.5f, 1.0f), 0.8f); // rough single scattering loses > 20%
    EXPECT_GT(specularAlbedo(0.5f, 0.05f), 0.97f);
}

TEST(Brdf, EnergyIsNeverCreated) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int k = 0; k < 24; ++k) {
        SurfaceParameters s;
        s.baseColor = glm::vec3(1); // the worst case
        s.metallic = u(rng) < 0.3f ? 1.0f : u(rng);
        s.roughness = u(rng);
        s.specular = 0.02f + 0.1f * u(rng);
        s.energyCompensation = k % 2 == 0;
        const float mu = 0.05f + 0.95f * u(rng);
        const glm::vec3 e = albedo(s, mu, 200000, std::uint32_t(k));
        EXPECT_LE(std::max({e.x, e.y, e.z}), 1.0f + 0.01f)
            << "metallic " << s.metallic << " roughness " << s.roughness << " mu " << mu;
    }
}

TEST(Brdf, Reciprocity) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const glm::vec3 n(0, 0, 1);
    for (int k = 0; k < 200; ++k) {
        SurfaceParameters s;
        s.baseColor = glm::vec3(0.9f, 0.5f, 0.2f);
        s.metallic = (u(rng) + 1) / 2;
        s.roughness = (u(rng) + 1) / 2;
        s.energyCompensation = k % 2 == 0;
        const glm::vec3 a = glm::normalize(glm::vec3(u(rng), u(rng), std::abs(u(rng)) + 0.05f));
        const glm::vec3 b = glm::normalize(glm::vec3(u(rng), u(rng), std::abs(u(rng)) + 0.05f));
        const glm::vec3 f1 = evaluateBrdf(s, n, a, b), f2 = evaluateBrdf(s, n, b, a);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(f1[c], f2[c], 1e-5f * std::max(1.0f, f1[c]));
    }
}

TEST(Brdf, EnvironmentReflectanceMatchesTheIntegral) {
    for (float roughness : {0.2f, 0.6f})
        for (float metallic : {0.0f, 1.0f}) {
            SurfaceParameters s;
            s.baseColor = glm::vec3(0.7f, 0.4f, 0.1f);
            s.metallic = metallic;
            s.roughness = roughness;
            const float mu = 0.6f;
            const glm::vec3 mc = albedo(s, mu, 400000, 9);
            const BrdfLobes env = environmentReflectance(s, mu);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(env.diffuse[c] + env.specular[c], mc[c], 0.01f)
                    << roughness << " " << metallic;
        }
}

// Brute-force mean of ggxD over the normals n + x spanU + y spanV, x, y in [-1/2, 1/2].
double sampledFootprintMean(const glm::vec3& n, const glm::vec3& h, float alpha,
                            const NormalFootprint& f, int steps) {
    double sum = 0;
    for (int j = 0; j < steps; ++j)
        for (int i = 0; i < steps; ++i) {
            const float x = (i + 0.5f) / steps - 0.5f, y = (j + 0.5f) / steps - 0.5f;
            const glm::vec3 m = glm::normalize(n + x * f.spanU + y * f.spanV);
            sum += ggxD(glm::dot(m, h), alpha);
        }
    return sum / (double(steps) * steps);
}

TEST(Brdf, FootprintMeanMatchesTheSampledMean) {
    const glm::vec3 n(0, 0, 1);
    const float alpha = 0.0064f;
    // A rectangle, and a segment (a grid's pole: one span of zero length).
    NormalFootprint rectangle, segment;
    rectangle.spanU = glm::vec3(0.06f, 0, 0), rectangle.spanV = glm::vec3(0, 0.03f, 0);
    segment.spanV = glm::vec3(0, 0.04f, 0);
    for (const NormalFootprint& f : {rectangle, segment})
        // Half vectors at the footprint's centre, inside it and outside it.
        for (const glm::vec2 off :
             {glm::vec2(0, 0), glm::vec2(0.02f, -0.01f), glm::vec2(0.05f, 0.03f)}) {
            const glm::vec3 h = glm::normalize(glm::vec3(off, 1));
            const double want = sampledFootprintMean(n, h, alpha, f, 600);
            EXPECT_NEAR(ggxDFootprint(n, h, alpha, f), want, 0.01 * want)
                << off.x << " " << off.y << " " << f.spanU.x;
        }
}

TEST(Brdf, FootprintTendsToTheLobeAsItShrinks) {
    const glm::vec3 n = glm::normalize(glm::vec3(0.1f, 0.2f, 1));
    const glm::vec3 h = glm::normalize(n + glm::vec3(0.004f, -0.003f, 0));
    const float alpha = 0.0064f, d = ggxD(glm::dot(n, h), alpha);
    NormalFootprint f;
    EXPECT_EQ(ggxDFootprint(n, h, alpha, f), d);
    float previous = HUGE_VALF;
    for (float span : {0.02f, 0.005f, 0.001f, 0.0002f}) {
        f.spanU = span * glm::normalize(glm::cross(n, glm::vec3(0, 1, 0)));
        f.spanV = span * glm::normalize(glm::cross(n, f.spanU));
        const float error = std::abs(ggxDFootprint(n, h, alpha, f) - d) / d;
        EXPECT_LT(error, previous) << span;
        previous = error;
    }
    EXPECT_LT(previous, 1e-3f);
}

} // namespace
} // namespace render
