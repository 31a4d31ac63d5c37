#include "brdf.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr int kLut = 32; // cos(theta) and roughness resolution of the tables

float alphaOf(float roughness) {
    return std::max(1e-3f, roughness * roughness);
}

// Van der Corput radical inverse: the second coordinate of the Hammersley set.
float radicalInverse(std::uint32_t i) {
    i = (i << 16) | (i >> 16);
    i = ((i & 0x55555555u) << 1) | ((i & 0xAAAAAAAAu) >> 1);
    i = ((i & 0x33333333u) << 2) | ((i & 0xCCCCCCCCu) >> 2);
    i = ((i & 0x0F0F0F0Fu) << 4) | ((i & 0xF0F0F0F0u) >> 4);
    i = ((i & 0x00FF00FFu) << 8) | ((i & 0xFF00FF00u) >> 8);
    return float(i) * 2.3283064365386963e-10f;
}

// Tables of the specular lobe for F = 1 (E), its Schlick split (A: weight of F0, B: the rest)
// and the diffuse lobe's (1 - Fc) factor, integrated once with 4096 Hammersley points a cell.
struct Tables {
    std::array<float, kLut * kLut> e{}, a{}, b{};
    std::array<float, kLut> eAverage{}, aAverage{}, bAverage{};
    Tables() {
        constexpr int n = 4096;
        for (int r = 0; r < kLut; ++r) {
            const float alpha = alphaOf(float(r) / (kLut - 1));
            for (int m = 0; m < kLut; ++m) {
                const float mu = (m + 0.5f) / kLut;
                const glm::vec3 v(std::sqrt(1 - mu * mu), 0, mu);
                double se = 0, sa = 0, sb = 0;
                for (int i = 0; i < n; ++i) {
                    const glm::vec3 h = sampleGgxHalfVector(alpha, (i + 0.5f) / n,
                                                            radicalInverse(std::uint32_t(i)));
                    const float vh = glm::dot(v, h);
                    const glm::vec3 l = 2.0f * vh * h - v;
                    if (l.z <= 0 || vh <= 0) continue;
                    const float w = smithVisibility(l.z, mu, alpha) * 4.0f * l.z * vh / h.z;
                    const float fc = std::pow(1 - vh, 5.0f);
                    se += w, sa += (1 - fc) * w, sb += fc * w;
                }
                e[std::size_t(r * kLut + m)] = float(se / n);
                a[std::size_t(r * kLut + m)] = float(sa / n);
                b[std::size_t(r * kLut + m)] = float(sb / n);
            }
            double ea = 0, aa = 0, ba = 0;
            for (int m = 0; m < kLut; ++m) {
                const double w = ((m + 0.5) / kLut) * 2.0 / kLut; // 2 mu dmu
                const std::size_t k = std::size_t(r * kLut + m);
                ea += e[k] * w, aa += a[k] * w, ba += b[k] * w;
            }
            eAverage[std::size_t(r)] = float(ea), aAverage[std::size_t(r)] = float(aa),
            bAverage[std::size_t(r)] = float(ba);
        }
    }
    // Bilinear in (cos theta, roughness).
    static float lookup(const std::array<float, kLut * kLut>& t, float mu, float roughness) {
        const float x = std::clamp(mu * kLut - 0.5f, 0.0f, float(kLut - 1)),
                    y = std::clamp(roughness, 0.0f, 1.0f) * (kLut - 1);
        const int x0 = std::min(int(x), kLut - 2), y0 = std::min(int(y), kLut - 2);
        const float fx = x - x0, fy = y - y0;
        auto at = [&](int yy, int xx) { return t[std::size_t(yy * kLut + xx)]; };
        return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
               fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
    }
};

const Tables& tables() {
    static const Tables t;
    return t;
}

float averageOf(const std::array<float, kLut>& t, float roughness) {
    const float y = std::clamp(roughness, 0.0f, 1.0f) * (kLut - 1);
    const int y0 = std::min(int(y), kLut - 2);
    const float f = y - y0;
    return (1 - f) * t[std::size_t(y0)] + f * t[std::size_t(y0 + 1)];
}

glm::vec3 f0Of(const SurfaceParameters& s) {
    return glm::mix(glm::vec3(s.specular), s.baseColor, s.metallic);
}

// Kulla-Conty's Fresnel of multiply scattered light, per channel.
glm::vec3 multipleScatteringFresnel(const glm::vec3& f0, float eAvg) {
    const glm::vec3 fAvg = f0 + (1.0f - f0) / 21.0f;
    return fAvg * fAvg * eAvg / (1.0f - fAvg * (1.0f - eAvg));
}

} // namespace

glm::vec3 fresnelSchlick(const glm::vec3& f0, float cosTheta) {
    const float c = std::clamp(1.0f - cosTheta, 0.0f, 1.0f);
    const float c2 = c * c;
    return f0 + (1.0f - f0) * (c2 * c2 * c);
}

float ggxD(float nDotH, float alpha) {
    alpha = std::max(alpha, 1e-3f);
    const float a2 = alpha * alpha;
    const float d = nDotH * nDotH * (a2 - 1) + 1;
    return a2 / (kPi * d * d);
}

float smithVisibility(float nDotL, float nDotV, float alpha) {
    const float a2 = alpha * alpha;
    const float gv = nDotL * std::sqrt(nDotV * nDotV * (1 - a2) + a2);
    const float gl = nDotV * std::sqrt(nDotL * nDotL * (1 - a2) + a2);
    return 0.5f / std::max(gv + gl, 1e-12f);
}

namespace {

// Integral of 1 / (x^2 + y^2 + c2)^2 over [0, x] x [0, y], signed by the quadrant of (x, y).
// Double precision: the mean over a small rectangle is a difference of close values.
double lobeCorner(double x, double y, double c2) {
    const double ax = std::abs(x), ay = std::abs(y);
    const double sx = std::sqrt(ax * ax + c2), sy = std::sqrt(ay * ay + c2);
    const double v = (ax / sx * std::atan(ay / sx) + ay / sy * std::atan(ax / sy)) / (2 * c2);
    return (x < 0) != (y < 0) ? -v : v;
}

} // namespace

float ggxDFootprint(const glm::vec3& n, const glm::vec3& h, float alpha,
                    const NormalFootprint& footprint) {
    alpha = std::max(alpha, 1e-3f);
    const float nh = std::clamp(glm::dot(n, h), -1.0f, 1.0f);
    // Orthonormal tangent axes: along the longer span and across it (the skew is ignored); a
    // span of zero length still has its axis, so h's offset along it counts.
    const bool uLonger =
        glm::dot(footprint.spanU, footprint.spanU) >= glm::dot(footprint.spanV, footprint.spanV);
    glm::vec3 major = uLonger ? footprint.spanU : footprint.spanV;
    major -= glm::dot(major, n) * n;
    const float majorLength = glm::length(major);
    if (!(majorLength > 0)) return ggxD(nh, alpha);
    const glm::vec3 e1 = major / majorLength, e2 = glm::normalize(glm::cross(n, e1));
    const float minorLength = std::abs(glm::dot(uLonger ? footprint.spanV : footprint.spanU, e2));
    const glm::vec3 eu = uLonger ? e1 : e2, ev = uLonger ? e2 : e1;
    const float a = uLonger ? majorLength : minorLength, b = uLonger ? minorLength : majorLength;
    // h's offset from n in those axes, in radians.
    glm::vec3 t = h - nh * n;
    const float tl = glm::length(t), theta = std::atan2(tl, nh);
    t = tl > 0 ? t * (theta / tl) : glm::vec3(0);
    const float hx = glm::dot(t, eu), hy = glm::dot(t, ev);
    const double c2 = double(alpha) * alpha, q = double(theta) * theta + c2;
    // Mean of the small-angle lobe over the rectangle; a side far below alpha counts as one.
    const double ua = std::max(double(a), 1e-3 * alpha), ub = std::max(double(b), 1e-3 * alpha);
    const double x0 = -0.5 * ua - hx, x1 = 0.5 * ua - hx, y0 = -0.5 * ub - hy, y1 = 0.5 * ub - hy;
    const double mean = (lobeCorner(x1, y1, c2) - lobeCorner(x0, y1, c2) - lobeCorner(x1, y0, c2) +
                         lobeCorner(x0, y0, c2)) /
                        (ua * ub);
    return ggxD(nh, alpha) * float(mean * q * q);
}

float widenedRoughness(float roughness, float normalVariance) {
    if (!(normalVariance > 0)) return roughness;
    const float a = roughness * roughness;
    return std::sqrt(std::sqrt(std::min(1.0f, a * a + normalVariance)));
}

float specularAlbedo(float cosTheta, float roughness) {
    return Tables::lookup(tables().e, cosTheta, roughness);
}

float specularAlbedoAverage(float roughness) {
    return averageOf(tables().eAverage, roughness);
}

namespace {

// Directional albedo of the dielectric specular lobe (F0 = s.specular, compensation included)
// and its cosine-weighted average: what the diffuse layer below it does not receive.
float dielectricSpecularAlbedo(const SurfaceParameters& s, float mu) {
    const Tables& t = tables();
    float e =
        s.specular * Tables::lookup(t.a, mu, s.roughness) + Tables::lookup(t.b, mu, s.roughness);
    if (s.energyCompensation)
        e += (1 - specularAlbedo(mu, s.roughness)) *
             multipleScatteringFresnel(glm::vec3(s.specular), specularAlbedoAverage(s.roughness)).x;
    return std::min(e, 1.0f);
}

float dielectricSpecularAverage(const SurfaceParameters& s) {
    float e = s.specular * averageOf(tables().aAverage, s.roughness) +
              averageOf(tables().bAverage, s.roughness);
    if (s.energyCompensation) {
        const float eAvg = specularAlbedoAverage(s.roughness);
        e += (1 - eAvg) * multipleScatteringFresnel(glm::vec3(s.specular), eAvg).x;
    }
    return std::min(e, 0.999f);
}

} // namespace

BrdfLobes evaluateLobes(const SurfaceParameters& s, const glm::vec3& n, const glm::vec3& l,
                        const glm::vec3& v, const NormalFootprint& footprint) {
    BrdfLobes out;
    const float nl = glm::dot(n, l), nv = glm::dot(n, v);
    if (nl <= 0 || nv <= 0) return out;
    const glm::vec3 h = glm::normalize(l + v);
    const float nh = std::max(0.0f, glm::dot(n, h)), vh = std::max(0.0f, glm::dot(v, h));
    const float alpha = alphaOf(s.roughness);
    const glm::vec3 f0 = f0Of(s);
    const glm::vec3 f = fresnelSchlick(f0, vh);
    const float d = footprint.empty() ? ggxD(nh, alpha) : ggxDFootprint(n, h, alpha, footprint);
    out.specular = d * smithVisibility(nl, nv, alpha) * f;
    if (s.energyCompensation) {
        const float eAvg = specularAlbedoAverage(s.roughness);
        const float lobe = (1 - specularAlbedo(nl, s.roughness)) *
                           (1 - specularAlbedo(nv, s.roughness)) /
                           (kPi * std::max(1e-6f, 1 - eAvg));
        out.specular += lobe * multipleScatteringFresnel(f0, eAvg);
    }
    // The diffuse layer gets what the dielectric specular lobe leaves, in both directions
    // (reciprocal, and integrating to base * (1 - Es(mu_v)) so the sum never exceeds 1).
    out.diffuse = (1 - s.metallic) * s.baseColor * (1 - dielectricSpecularAlbedo(s, nl)) *
                  (1 - dielectricSpecularAlbedo(s, nv)) /
                  (kPi * (1 - dielectricSpecularAverage(s)));
    return out;
}

glm::vec3 evaluateBrdf(const SurfaceParameters& s, const glm::vec3& n, const glm::vec3& l,
                       const glm::vec3& v) {
    const BrdfLobes b = evaluateLobes(s, n, l, v);
    return b.diffuse + b.specular;
}

BrdfLobes environmentReflectance(const SurfaceParameters& s, float nDotV) {
    BrdfLobes out;
    const float mu = std::clamp(nDotV, 0.0f, 1.0f);
    const Tables& t = tables();
    const glm::vec3 f0 = f0Of(s);
    out.specular =
        f0 * Tables::lookup(t.a, mu, s.roughness) + glm::vec3(Tables::lookup(t.b, mu, s.roughness));
    if (s.energyCompensation) {
        // The compensation lobe integrates to (1 - E(mu)) * Fms over a uniform environment.
        out.specular += (1 - specularAlbedo(mu, s.roughness)) *
                        multipleScatteringFresnel(f0, specularAlbedoAverage(s.roughness));
    }
    out.diffuse = (1 - s.metallic) * s.baseColor * (1 - dielectricSpecularAlbedo(s, mu));
    return out;
}

glm::vec3 sampleGgxHalfVector(float alpha, float u1, float u2) {
    alpha = std::max(alpha, 1e-3f);
    const float cos2 = (1 - u1) / (1 + (alpha * alpha - 1) * u1);
    const float c = std::sqrt(std::max(0.0f, cos2)), sn = std::sqrt(std::max(0.0f, 1 - cos2));
    const float phi = 2 * kPi * u2;
    return {sn * std::cos(phi), sn * std::sin(phi), c};
}

} // namespace render
