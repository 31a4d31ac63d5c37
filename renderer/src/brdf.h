// The metallic/roughness surface model: GGX (Trowbridge-Reitz) microfacets with height-correlated
// Smith masking-shadowing and Schlick's Fresnel; a Lambert diffuse layer under the dielectric
// specular that receives what the specular leaves in both directions, (1 - Es(l))(1 - Es(v)) /
// (1 - Es_avg), so the sum is reciprocal and never creates energy; and optional multiple-
// scattering energy compensation (Kulla and Conty 2017: a reciprocal lobe that returns the energy
// single scattering loses, from a tabulated directional albedo).
//
// Directions are unit vectors in any frame; n is the unit normal. Values are per colour channel.
#pragma once

#include <glm/glm.hpp>

namespace render {

struct SurfaceParameters {
    glm::vec3 baseColor{0.8f};
    float metallic = 0;
    float roughness = 0.5f; ///< perceptual; alpha = roughness^2
    float specular = 0.04f; ///< F0 of the dielectric part
    bool energyCompensation = true;
};

/// Schlick's Fresnel: f0 at normal incidence (cosTheta = 1), 1 at grazing (cosTheta = 0).
glm::vec3 fresnelSchlick(const glm::vec3& f0, float cosTheta);

/// GGX normal distribution D(h) for alpha = roughness^2 (alpha clamped to >= 1e-3).
float ggxD(float nDotH, float alpha);

/// Height-correlated Smith visibility V = G2 / (4 |n.l| |n.v|).
float smithVisibility(float nDotL, float nDotV, float alpha);

/// The specular lobe's directional albedo for F = 1 (single scattering), tabulated over
/// cos(theta) and roughness, and its cosine-weighted average over directions.
float specularAlbedo(float cosTheta, float roughness);
float specularAlbedoAverage(float roughness);

/// The normals a shading point stands for: n + x spanU + y spanV, x and y uniform in
/// [-1/2, 1/2] (spanU, spanV in the tangent plane, lengths in radians). Zero spans: n alone.
struct NormalFootprint {
    glm::vec3 spanU{0}, spanV{0};
    bool empty() const { return spanU == glm::vec3(0) && spanV == glm::vec3(0); }
};

/// GGX D averaged over a footprint of normals around n (closed form of the small-angle lobe
/// alpha^2 / (pi (theta^2 + alpha^2)^2) over the rectangle, as a ratio to that lobe at n, times
/// ggxD at n). Equals ggxD(n.h, alpha) for an empty footprint and tends to it as it shrinks.
float ggxDFootprint(const glm::vec3& n, const glm::vec3& h, float alpha,
                    const NormalFootprint& footprint);

/// The BRDF f(l, v) (per steradian), both directions on the normal's side; 0 otherwise.
glm::vec3 evaluateBrdf(const SurfaceParameters& s, const glm::vec3& n, const glm::vec3& l,
                       const glm::vec3& v);

/// Split into the two AOV lobes (their sum is evaluateBrdf).
struct BrdfLobes {
    glm::vec3 diffuse{0}, specular{0};
};
/// A non-empty footprint averages the single-scattering lobe's D over it (ggxDFootprint).
BrdfLobes evaluateLobes(const SurfaceParameters& s, const glm::vec3& n, const glm::vec3& l,
                        const glm::vec3& v, const NormalFootprint& footprint = {});

/// Reflectance to a uniform environment of radiance 1 seen from v (the split-sum of the lobes,
/// exact for a constant environment): diffuse and specular parts.
BrdfLobes environmentReflectance(const SurfaceParameters& s, float nDotV);

/// Specular anti-aliasing: the perceptual roughness whose alpha^2 is roughness^4 +
/// normalVariance (at most 1), the lobe widened by the spread of normals a shading point stands
/// for (normalVariance in squared radians). `roughness` itself when normalVariance <= 0.
float widenedRoughness(float roughness, float normalVariance);

/// Samples a half vector with density D(h) (n.h) for
/// the unit-square point (u1, u2), in the frame where n = +Z.
glm::vec3 sampleGgxHalfVector(float alpha, float u1, float u2);

} // namespace render
