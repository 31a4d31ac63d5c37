#include "volume.h"

#include "ray_tracer.h"
#include "volume_geometry.h"
#include "volume_quadrature.h"
#include "volume_shadows.h"
#include "world_geometry.h"

#include <deep/error.h>

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;
const glm::vec3 kLuma(0.2126f, 0.7152f, 0.0722f); // Rec. 709: picks the densest medium
// Quadrature pieces span at most this optical depth (larger ones are cut geometrically) ...
constexpr float kMaxPieceDepth = 1.0f;
// ... and at most this angle (radians) seen from a point light, times (1 - |g|) for peaked phases.
constexpr float kMaxPieceAngle = 0.4f;
// Equiangular pieces narrower than these angles, and thinner than the same optical depths, take
// 2 and 3 Gauss nodes instead of quadratureOrder: the rule's error falls as the width to the
// power 2n, so on them the lower orders stay below float precision (docs/renderer.md,
// "Performance": most pieces are one texel of a spot's projected image).
constexpr double kTwoNodeWidth = 0.01, kThreeNodeWidth = 0.1;

float henyeyGreenstein(float g, float cosTheta) {
    const float d = std::max(1e-12f, 1 + g * g - 2 * g * cosTheta);
    return (1 - g * g) / (4 * kPi * d * std::sqrt(d));
}

// integral over [0, x] of exp(-s u) du, per channel: finite for s == 0 and for huge s.
glm::vec3 extinctionIntegral(const glm::vec3& s, float x) {
    glm::vec3 r;
    for (int c = 0; c < 3; ++c)
        r[c] = s[c] * x > 1e-7f ? float(-std::expm1(-double(s[c]) * x) / s[c]) : x;
    return r;
}

// exp(-v) per channel; equal channels (grey media) share one exp, which gives the same bits.
glm::vec3 expNeg(const glm::vec3& v) {
    const float x = std::exp(-v.x);
    const float y = v.y == v.x ? x : std::exp(-v.y);
    return {x, y, v.z == v.y ? y : std::exp(-v.z)};
}

// tan(x) for |x| < 0.1 by its Taylor series to x^13 (the next term is 1.5e-17 of it there).
double tanSmall(double x) {
    const double x2 = x * x;
    return x * (1 + x2 * (1.0 / 3 +
                          x2 * (2.0 / 15 +
                                x2 * (17.0 / 315 +
                                      x2 * (62.0 / 2835 +
                                            x2 * (1382.0 / 155925 + x2 * (21844.0 / 6081075)))))));
}

// atan(x) for 0 <= x < 0.1 by its series to x^15 (the next term is 6e-18 of it there).
double atanSmall(double x) {
    const double x2 = x * x;
    return x * (1 - x2 * (1.0 / 3 -
                          x2 * (1.0 / 5 -
                                x2 * (1.0 / 7 -
                                      x2 * (1.0 / 9 - x2 * (1.0 / 11 -
                                                            x2 * (1.0 / 13 - x2 * (1.0 / 15))))))));
}

void sortUnique(std::vector<float>& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
}

// v[0, from) and v[from, end) each ascending (the second sorted here if it is not): v ascending,
// through `tmp`, without allocating once the buffers have grown.
void mergeTail(std::vector<float>& v, std::size_t from, std::vector<float>& tmp) {
    const auto mid = v.begin() + std::ptrdiff_t(from);
    if (!std::is_sorted(mid, v.end())) std::sort(mid, v.end());
    if (from == 0 || mid == v.end() || !(*mid < *(mid - 1))) return;
    tmp.resize(v.size());
    std::merge(v.begin(), mid, mid, v.end(), tmp.begin());
    v.swap(tmp);
}

struct MediumData {
    MediumRegion region;
    glm::vec3 sigmaS, sigmaT;
    float g;
    float hgScale, hgBase, hgSlope; // (1 - g^2) / 4 pi, 1 + g^2, 2 g
};

// A light's geometry for the closed-form cuts (the same frame LightSet uses for the texture).
struct LightGeometry {
    LightKind kind;
    glm::vec3 position, axis, right, up;
    float cosOuter = -1, cosInner = -1, tanCone = 1;
    bool shadows = true, active = true;
    int texWidth = 0, texHeight = 0;
    std::vector<std::uint8_t> constantCell; // (W+1) x (H+1): bilinear cell has 4 equal texels
    // The slopes q of the texel-centre lines k (textureCuts), made once rather than a division
    // a line a ray crosses: lineX[k] = ((2k + 1) / W - 1) tanCone, lineY[k] its negative in H.
    std::vector<float> lineX, lineY;
    // LightSet::sample's terms for the quadrature's own evaluation (pointSource)
    glm::vec3 power{0};
    float edgeScale = 0; // 1 / (cosInner - cosOuter); 0 when the edge is hard
    float texScale = 0;  // 0.5 / tanCone
    LookupImage texture;
};

// A stretch of one light's visibility along the ray: constant `visibility` (0 = dark or outside
// the light's reach), or varying (Hybrid: marched).
struct Piece {
    float t0, t1;
    bool varying;
    float visibility;
};

// Where a ray crosses the texel-centre line k of a spot's projected image.
struct TexelCrossing {
    float t;
    int k;
    bool operator<(const TexelCrossing& o) const { return t < o.t; }
};

struct Scratch {
    struct Interval {
        float t0, t1;
        int medium;
    };
    std::vector<Interval> intervals;
    std::vector<float> breaks, cuts, runCuts, subCuts, merged;
    std::vector<TexelCrossing> crossings;
    std::vector<int> active;
    std::vector<ShadowInterval> shadows;
    std::vector<float> events;
    std::vector<Piece> pieces;        // every light's, one after the other
    std::vector<std::size_t> pieceAt; // per light: first piece; one past the end last
    std::vector<std::size_t> cursor;  // per light: the piece of the current segment
};

} // namespace

struct VolumeIntegrator::Impl {
    const Scene& scene;
    const LightSet& lights;
    const RayTracer& tracer;
    VolumeOptions options;
    std::vector<MediumData> media;
    std::vector<LightGeometry> geometry;
    bool translucentOccluders = false;
    GaussLegendre gauss, gauss2, gauss3; // quadratureOrder, and at most 2 and 3 nodes
    ShadowVolumes volumes;

    Impl(const Scene& s, const LightSet& l, const RayTracer& t, const VolumeOptions& o)
        : scene(s), lights(l), tracer(t), options(o), gauss(std::clamp(o.quadratureOrder, 1, 64)),
          gauss2(std::clamp(o.quadratureOrder, 1, 2)), gauss3(std::clamp(o.quadratureOrder, 1, 3)),
          volumes(s, buildWorldGeometry(s), std::size_t(std::max(0, o.maxShadowTriangles))) {}

    // Per-ray state.
    struct Ray {
        glm::vec3 o, d, dir; // dir = d / len
        float len, time;
        VolumeStats* stats;
        // The equiangular angle of the last quadrature piece's end, for the next piece, which
        // starts there (the same atan of the same argument).
        mutable std::size_t angleLight = ~std::size_t(0);
        mutable float angleAt = 0;
        mutable double angle = 0;
        // The ray's closest approach to that light (tc, at distance h; lh = len / h, 0 when the
        // ray passes through the light), made once a ray.
        mutable std::size_t approachLight = ~std::size_t(0);
        mutable float tc = 0, h = 0;
        mutable double lh = 0;
    };
    // A segment's medium: total coefficients and the media present (indices in `active`).
    struct Density {
        glm::vec3 sigmaT{0};
        const int* media = nullptr;
        int count = 0;
        float maxG = 0;
    };

    glm::vec3 point(const Ray& r, float t) const { return r.o + r.d * t; }

    // Unshadowed in-scattering of light j at parameter t: sigma_s * phase * radiance, attenuated
    // by every medium between the point and the light and by `extraDepth` more (one exp for both).
    glm::vec3 source(std::size_t j, const Ray& r, const Density& den, float t,
                     const glm::vec3& extraDepth = glm::vec3(0)) const {
        const glm::vec3 x = point(r, t);
        LightSample ls;
        if (r.stats) ++r.stats->sourceEvaluations;
        if (!lights.sample(j, x, ls)) return glm::vec3(0);
        const float cosTheta = glm::dot(ls.toLight, r.dir);
        glm::vec3 scatter(0);
        for (int k = 0; k < den.count; ++k) {
            const MediumData& m = media[std::size_t(den.media[k])];
            scatter += m.sigmaS * henyeyGreenstein(m.g, cosTheta);
        }
        glm::vec3 depth(0);
        for (const MediumData& m : media) {
            const float c = m.region.chord(x, ls.toLight, ls.distance);
            if (c > 0) depth += m.sigmaT * c;
        }
        return ls.radiance * scatter * expNeg(depth + extraDepth);
    }

    // source() for a point or spot light: LightSet::sample's terms with its divisions folded
    // into two (a reciprocal square root, the texture's projection) and the image looked up
    // in place.
    glm::vec3 pointSource(const LightGeometry& g, const Ray& r, const Density& den, float t,
                          const glm::vec3& extraDepth) const {
        if (r.stats) ++r.stats->sourceEvaluations;
        const glm::vec3 x = point(r, t);
        const glm::vec3 v = g.position - x;
        const float dist2 = glm::dot(v, v);
        if (!(dist2 > 0)) return glm::vec3(0);
        const float inv = 1 / std::sqrt(dist2);
        const glm::vec3 toLight = v * inv;
        glm::vec3 radiance = g.power * (inv * inv);
        if (g.kind == LightKind::Spot) {
            const float c = -glm::dot(toLight, g.axis);
            if (c <= g.cosOuter) return glm::vec3(0);
            if (g.edgeScale > 0) {
                const float e = std::min(1.0f, (c - g.cosOuter) * g.edgeScale);
                radiance *= e * e * (3 - 2 * e);
            } else if (c < g.cosInner) {
                return glm::vec3(0);
            }
            if (!g.texture.empty()) {
                const float k = g.texScale / glm::dot(v, g.axis); // dot(v, axis) < 0 here
                radiance *= g.texture.lookupClamped(0.5f + glm::dot(v, g.right) * k,
                                                    0.5f - glm::dot(v, g.up) * k);
            }
        }
        const float cosTheta = glm::dot(toLight, r.dir);
        glm::vec3 scatter(0);
        for (int k = 0; k < den.count; ++k) {
            const MediumData& m = media[std::size_t(den.media[k])];
            const float d = std::max(1e-12f, m.hgBase - m.hgSlope * cosTheta);
            scatter += m.sigmaS * (m.hgScale / (d * std::sqrt(d)));
        }
        glm::vec3 depth = extraDepth;
        const float dist = dist2 * inv;
        for (const MediumData& m : media) {
            const float ch = m.region.chord(x, toLight, dist);
            if (ch > 0) depth += m.sigmaT * ch;
        }
        return radiance * scatter * expNeg(depth);
    }

    // Surface transmittance from the point at t towards light j (1 - opacity per crossing).
    float visibility(std::size_t j, const Ray& r, float t) const {
        const LightGeometry& g = geometry[j];
        if (!g.shadows) return 1.0f;
        const glm::vec3 x = point(r, t);
        glm::vec3 toLight;
        float distance = HUGE_VALF;
        if (g.kind == LightKind::Directional) {
            toLight = -g.axis;
        } else {
            const glm::vec3 v = g.position - x;
            distance = glm::length(v);
            if (!(distance > 0)) return 1.0f;
            toLight = v / distance;
        }
        const float eps =
            1e-4f * std::max(1.0f, std::max({std::abs(x.x), std::abs(x.y), std::abs(x.z)}));
        const float far = std::isfinite(distance) ? distance * (1 - 1e-4f) - eps : 1e30f;
        if (far <= eps) return 1.0f;
        if (r.stats) ++r.stats->shadowRays;
        if (!translucentOccluders) {
            SurfaceHit h;
            return tracer.nearestHit(x, toLight, eps, far, r.time, h) ? 0.0f : 1.0f;
        }
        thread_local std::vector<SurfaceHit> hits;
        tracer.allHits(x, toLight, eps, far, r.time, 64, hits);
        float v = 1.0f;
        for (const SurfaceHit& h : hits) {
            v *= 1.0f - float(scene.objects[std::size_t(h.object)].material.opacity);
            if (v <= 0.0f) return 0.0f;
        }
        return v;
    }

    // Ray marching of light j over [s0, s1] on the grid of step h from `origin` (the medium
    // interval's start); returns the radiance sent towards s0.
    glm::vec3 march(std::size_t j, const Ray& r, const Density& den, float s0, float s1,
                    float origin, float h) const {
        glm::vec3 sum(0);
        const glm::vec3 sigma = den.sigmaT * r.len;
        double k = std::floor((double(s0) - origin) / h);
        for (float a = s0; a < s1;) {
            const float b = std::min(s1, float(origin + (k + 1) * h));
            ++k;
            if (!(b > a)) continue;
            const float mid = 0.5f * (a + b);
            const glm::vec3 s = source(j, r, den, mid);
            if (s != glm::vec3(0)) {
                const float v = visibility(j, r, mid);
                if (v > 0)
                    sum += s * v * expNeg(sigma * (a - s0)) * extinctionIntegral(sigma, b - a);
            }
            a = b;
        }
        return sum * r.len;
    }

    // Gauss-Legendre over [a, b] (a piece where the integrand is smooth) of light j's source
    // times the extinction from s0; in the equiangular variable for point and spot lights.
    glm::vec3 quadrature(std::size_t j, const Ray& r, const Density& den, float a, float b,
                         float s0) const {
        const glm::vec3 sigma = den.sigmaT * r.len;
        // the offset from s0 in double: at extreme densities a float ulp of t is optical depth
        const LightGeometry& g = geometry[j];
        auto f = [&](double t) {
            const glm::vec3 extinction = sigma * float(t - double(s0));
            return g.kind == LightKind::Directional ? source(j, r, den, float(t), extinction)
                                                    : pointSource(g, r, den, float(t), extinction);
        };
        glm::dvec3 sum(0);
        const int n = gauss.size();
        if (g.kind != LightKind::Directional) {
            // t = tc + h tan(theta) / len: the closest approach tc at distance h.
            if (r.approachLight != j) {
                r.approachLight = j;
                r.tc = glm::dot(g.position - r.o, r.d) / (r.len * r.len);
                r.h = glm::length(point(r, r.tc) - g.position);
                r.lh = r.h > 1e-7f * std::max(1.0f, glm::length(g.position)) ? r.len / double(r.h)
                                                                             : 0.0;
            }
            const float tc = r.tc, h = r.h;
            if (r.lh > 0) {
                const double T0 = (double(a) - tc) * r.lh, T1 = (double(b) - tc) * r.lh;
                const double th0 = r.angleLight == j && r.angleAt == a ? r.angle : std::atan(T0);
                // the piece's angle has the tangent (T1 - T0) / (1 + T0 T1): a narrow one by the
                // series
                const double cosRatio = 1 + T0 * T1, spanTan = (T1 - T0) / cosRatio;
                const double th1 = cosRatio > 0 && spanTan < kThreeNodeWidth
                                       ? th0 + atanSmall(spanTan)
                                       : std::atan(T1);
                r.angleLight = j, r.angleAt = b, r.angle = th1;
                const float maxAngle = kMaxPieceAngle * std::clamp(1.0f - den.maxG, 0.1f, 1.0f);
                const int chunks = std::max(1, int(std::ceil((th1 - th0) / maxAngle)));
                const double w = (th1 - th0) / chunks;
                const double depth = double(b - a) * std::max({sigma.x, sigma.y, sigma.z});
                const GaussLegendre& rule = w < kTwoNodeWidth && depth < kTwoNodeWidth ? gauss2
                                            : w < kThreeNodeWidth && depth < kThreeNodeWidth
                                                ? gauss3
                                                : gauss;
                // A narrow piece: tan(th0 + delta) = (T0 + tan delta) / (1 - T0 tan delta), with
                // T0 the atan's own argument and tan delta by its series.
                const bool narrow = chunks == 1 && w < kThreeNodeWidth;
                const double hl = h / double(r.len);
                // A chunk's nodes and weights first, then the source at each: the nodes' chains
                // of dependent double operations (series, division) no longer wait for one
                // another behind each evaluation, and the sum is taken in the same order.
                double nodeT[64], nodeW[64]; // quadratureOrder <= 64
                for (int c = 0; c < chunks; ++c) {
                    for (int i = 0; i < rule.size(); ++i) {
                        const double delta = w * (c + 0.5 * (1 + rule.node(i)));
                        double tn;
                        if (narrow) {
                            const double td = tanSmall(delta);
                            tn = (T0 + td) / (1 - T0 * td);
                        } else {
                            tn = std::tan(th0 + delta);
                        }
                        nodeT[i] = tc + hl * tn;
                        const double jac = hl * (1 + tn * tn); // dt/dtheta
                        nodeW[i] = 0.5 * w * rule.weight(i) * jac;
                    }
                    for (int i = 0; i < rule.size(); ++i) sum += glm::dvec3(f(nodeT[i])) * nodeW[i];
                }
                return glm::vec3(sum) * r.len;
            }
        }
        for (int i = 0; i < n; ++i) {
            const double t = a + double(b - a) * 0.5 * (1 + gauss.node(i));
            sum += glm::dvec3(f(t)) * (0.5 * double(b - a) * gauss.weight(i));
        }
        return glm::vec3(sum) * r.len;
    }

    // A smooth piece graded by optical depth: lengths d, d, 2d, 4d... from a, so that the
    // extinction within each quadrature piece stays resolved at any density.
    glm::vec3 gradedQuadrature(std::size_t j, const Ray& r, const Density& den, float a, float b,
                               float s0) const {
        const float sigmaMax = std::max({den.sigmaT.x, den.sigmaT.y, den.sigmaT.z}) * r.len;
        if (!((b - a) * sigmaMax > kMaxPieceDepth)) return quadrature(j, r, den, a, b, s0);
        glm::vec3 sum(0);
        float width = kMaxPieceDepth / sigmaMax;
        for (float u = a; u < b;) {
            const float v = std::min(b, u + width);
            if (!(v > u)) break; // float resolution reached
            sum += quadrature(j, r, den, u, v, s0);
            u = v, width *= 2;
        }
        return sum;
    }

    // Where the projected texture of spot j varies along [s0, s1] (cells whose four texels
    // differ), as cuts: between two cuts the texture factor is constant or one bilinear cell.
    void textureCuts(const LightGeometry& g, const Ray& r, float s0, float s1,
                     std::vector<TexelCrossing>& crossings, std::vector<float>& cuts) const {
        const glm::vec3 w = r.o - g.position;
        const float a0 = glm::dot(w, g.axis), a1 = glm::dot(r.d, g.axis);
        const float r0 = glm::dot(w, g.right), r1 = glm::dot(r.d, g.right);
        const float u0 = glm::dot(w, g.up), u1 = glm::dot(r.d, g.up);
        const float W = float(g.texWidth), H = float(g.texHeight), tc = g.tanCone;
        auto X = [&](float t) {
            return 0.5f * W * (1 + (r0 + t * r1) / ((a0 + t * a1) * tc)) - 0.5f;
        };
        auto Y = [&](float t) {
            return 0.5f * H * (1 - (u0 + t * u1) / ((a0 + t * a1) * tc)) - 0.5f;
        };
        crossings.clear();
        auto lines = [&](float from, float to, int last, const std::vector<float>& slope, float p0,
                         float p1) {
            const int k0 = std::max(0, int(std::ceil(std::min(from, to))));
            const int k1 = std::min(last, int(std::floor(std::max(from, to))));
            if (k1 < k0) return;
            std::size_t n = crossings.size();
            crossings.resize(n + std::size_t(k1 - k0 + 1));
            for (int k = k0; k <= k1; ++k) {
                // the line of texel centres k: (p0 + t p1) / (a0 + t a1) = q
                const float q = slope[std::size_t(k)];
                const float den = p1 - q * a1;
                if (den == 0) continue;
                const float t = (q * a0 - p0) / den;
                if (t > s0 && t < s1) crossings[n++] = {t, k};
            }
            crossings.resize(n);
        };
        // Each family's crossings are monotone in t (a projective map of the line): reverse
        // the descending ones and merge rather than sort.
        const float x0 = X(s0), x1 = X(s1), y0 = Y(s0), y1 = Y(s1);
        lines(x0, x1, g.texWidth - 1, g.lineX, r0, r1);
        const std::size_t half = crossings.size();
        lines(y0, y1, g.texHeight - 1, g.lineY, u0, u1);
        auto ascending = [&](std::size_t b, std::size_t e) {
            if (e - b > 1 && crossings[e - 1] < crossings[b])
                std::reverse(crossings.begin() + std::ptrdiff_t(b),
                             crossings.begin() + std::ptrdiff_t(e));
            if (!std::is_sorted(crossings.begin() + std::ptrdiff_t(b),
                                crossings.begin() + std::ptrdiff_t(e)))
                std::sort(crossings.begin() + std::ptrdiff_t(b),
                          crossings.begin() + std::ptrdiff_t(e));
        };
        ascending(0, half);
        ascending(half, crossings.size());
        // The cell is projected once, in the first stretch; then crossing line k of a family
        // moves that family's cell index to k (the coordinate increasing along the ray) or k - 1.
        const bool xUp = x1 > x0, yUp = y1 > y0;
        int ix = 0, iy = 0;
        float prev = s0;
        bool prevConstant = true;
        for (std::size_t a = 0, b = half, i = 0; i <= crossings.size(); ++i) {
            const bool fromX =
                a < half && (b == crossings.size() || !(crossings[b] < crossings[a]));
            const TexelCrossing* e = i == crossings.size() ? nullptr
                                     : fromX               ? &crossings[a++]
                                                           : &crossings[b++];
            const float next = e ? e->t : s1;
            if (next > prev) {
                if (i == 0) {
                    const float mid = 0.5f * (prev + next);
                    ix = std::clamp(int(std::floor(X(mid))), -1, g.texWidth - 1);
                    iy = std::clamp(int(std::floor(Y(mid))), -1, g.texHeight - 1);
                }
                const bool c = g.constantCell[std::size_t(iy + 1) * std::size_t(g.texWidth + 1) +
                                              std::size_t(ix + 1)] != 0;
                if (i > 0 && !(c && prevConstant)) cuts.push_back(prev);
                prev = next, prevConstant = c;
            }
            if (e && fromX) ix = xUp ? e->k : e->k - 1;
            if (e && !fromX) iy = yUp ? e->k : e->k - 1;
        }
    }

    // Light j over a lit stretch [s0, s1] of a segment, without shadow rays.
    glm::vec3 lit(std::size_t j, const Ray& r, const Density& den, float s0, float s1,
                  Scratch& sc) const {
        const LightGeometry& g = geometry[j];
        if (g.kind != LightKind::Spot) return gradedQuadrature(j, r, den, s0, s1, s0);
        sc.subCuts.clear();
        sc.subCuts.push_back(s0);
        float cone[4];
        const int n = coneIntervals(g.position, g.axis, g.cosInner, r.o, r.d, s0, s1, cone);
        // the texture's cuts come in ascending order: insert the cone's two at most among them
        if (g.texWidth > 0) textureCuts(g, r, s0, s1, sc.crossings, sc.subCuts);
        sc.subCuts.push_back(s1);
        for (int i = 0; i < 2 * n; ++i)
            if (cone[i] > s0 && cone[i] < s1)
                sc.subCuts.insert(std::lower_bound(sc.subCuts.begin(), sc.subCuts.end(), cone[i]),
                                  cone[i]);
        sc.subCuts.erase(std::unique(sc.subCuts.begin(), sc.subCuts.end()), sc.subCuts.end());
        glm::vec3 sum(0);
        for (std::size_t i = 0; i + 1 < sc.subCuts.size(); ++i)
            sum += gradedQuadrature(j, r, den, sc.subCuts[i], sc.subCuts[i + 1], s0);
        return sum;
    }

    // Visibility of light j sampled by shadow rays over [a, b] (where the shadow volumes cannot
    // tell: inside an inexact occluder's bounding shadow): coarse samples between the cuts (a
    // surface is where visibility most often changes), bisection where two neighbours disagree.
    template <class Push>
    void sampled(std::size_t j, const Ray& r, float a, float b, const std::vector<float>& cuts,
                 float coarse, float tolerance, Push&& push) const {
        auto next = std::upper_bound(cuts.begin(), cuts.end(), a);
        while (a < b) {
            const float e = next != cuts.end() && *next < b ? *next++ : b;
            const int steps = std::max(1, int(std::ceil((e - a) / coarse)));
            const float inset = std::min(1e-4f * (e - a), 1e-3f * coarse);
            float tPrev = a, vPrev = visibility(j, r, a + inset);
            for (int k = 1; k <= steps; ++k) {
                const float t = k == steps ? e : a + (e - a) * float(k) / float(steps);
                const float v = visibility(j, r, k == steps ? e - inset : t);
                if (v == vPrev) {
                    push(tPrev, t, false, v);
                } else {
                    float lo = tPrev, hi = t, vLo = vPrev, vHi = v;
                    while (hi - lo > tolerance) {
                        const float mid = 0.5f * (lo + hi);
                        if (!(mid > lo && mid < hi)) break;
                        const float vm = visibility(j, r, mid);
                        if (vm == vLo)
                            lo = mid;
                        else
                            hi = mid, vHi = vm;
                    }
                    const float edge = 0.5f * (lo + hi);
                    push(tPrev, edge, false, vLo);
                    push(edge, t, false, vHi);
                }
                tPrev = t, vPrev = v;
            }
            a = e;
        }
    }

    // Light j's visibility along the medium interval [r0, r1], from the light's reach (a spot's
    // cone) and the shadow volumes of the occluders: outside every shadow volume the light is
    // seen; inside, Analytic knows the visibility in closed form (the product of the occluders'
    // transmittances) and Hybrid marches, as Wyman and Ramsey march between shadow boundaries.
    void buildPieces(std::size_t j, const Ray& r, float r0, float r1,
                     const std::vector<float>& cuts, Scratch& sc, std::vector<Piece>& out) const {
        const LightGeometry& g = geometry[j];
        auto push = [&](float t0, float t1, bool varying, float v) {
            if (!(t1 > t0)) return;
            if (!out.empty() && out.back().t1 == t0 && out.back().varying == varying &&
                out.back().visibility == v)
                out.back().t1 = t1;
            else
                out.push_back({t0, t1, varying, v});
        };
        float support[4] = {r0, r1, 0, 0};
        int count = g.active ? 1 : 0;
        if (g.active && g.kind == LightKind::Spot)
            count = coneIntervals(g.position, g.axis, g.cosOuter, r.o, r.d, r0, r1, support);
        sc.shadows.clear();
        if (count > 0 && g.shadows) {
            ShadowLight sl;
            sl.directional = g.kind == LightKind::Directional;
            sl.position = g.position, sl.travel = g.axis;
            volumes.intervals(sl, r.o, r.d, r0, r1, r.time, sc.shadows);
        }
        const float coarse = (r1 - r0) / float(std::max(1, options.coarseSteps));
        const float tolerance = std::max(1e-7f, options.boundaryTolerance) * (r1 - r0);
        const bool hybrid = options.method == VolumeMethod::Hybrid;
        float done = r0;
        for (int s = 0; s < count; ++s) {
            const float A = support[2 * s], B = support[2 * s + 1];
            push(done, A, false, 0.0f); // outside the cone
            sc.events.assign({A, B});
            for (const ShadowInterval& iv : sc.shadows) {
                if (iv.t0 > A && iv.t0 < B) sc.events.push_back(iv.t0);
                if (iv.t1 > A && iv.t1 < B) sc.events.push_back(iv.t1);
            }
            sortUnique(sc.events);
            if (hybrid) {
                // Wyman and Ramsey: march from the first shadow boundary to the last, integrate
                // the lit stretches before and after without marching.
                float first = B, last = A;
                for (const ShadowInterval& iv : sc.shadows)
                    if (iv.t1 > A && iv.t0 < B)
                        first = std::min(first, std::max(A, iv.t0)),
                        last = std::max(last, std::min(B, iv.t1));
                if (last > first) {
                    push(A, first, false, 1.0f);
                    push(first, last, true, 0.0f);
                    push(last, B, false, 1.0f);
                } else {
                    push(A, B, false, 1.0f);
                }
                done = B;
                continue;
            }
            for (std::size_t e = 0; e + 1 < sc.events.size(); ++e) {
                const float a = sc.events[e], b = sc.events[e + 1];
                const float mid = 0.5f * (a + b);
                float v = 1.0f;
                bool exact = true;
                for (const ShadowInterval& iv : sc.shadows)
                    if (iv.t0 <= mid && mid <= iv.t1) {
                        exact = exact && iv.exact;
                        v *= iv.transmittance;
                    }
                if (!exact)
                    sampled(j, r, a, b, cuts, coarse, tolerance, push);
                else
                    push(a, b, false, v);
            }
            done = B;
        }
        push(done, r1, false, 0.0f);
    }

    Density densityAt(float t, Scratch& sc) const {
        Density d;
        sc.active.clear();
        for (const Scratch::Interval& iv : sc.intervals)
            if (iv.t0 <= t && t <= iv.t1) sc.active.push_back(iv.medium);
        for (int m : sc.active) {
            d.sigmaT += media[std::size_t(m)].sigmaT;
            d.maxG = std::max(d.maxG, std::abs(media[std::size_t(m)].g));
        }
        d.media = sc.active.data();
        d.count = int(sc.active.size());
        return d;
    }

    // The depths (1 + depthRatio)^k strictly inside (r0, r1), at most kMaxLatticeCuts of them
    // (the nearest: a run from 1e-6 to 1e30 at ratio 0.1 would be 1,100). The same k gives the
    // same float on every ray.
    void depthLattice(float r0, float r1, std::vector<float>& cuts) const {
        constexpr int kMaxLatticeCuts = 1024;
        const double step = std::log1p(double(options.depthRatio));
        const double lo = std::max(double(r0), 1e-6 * double(r1));
        if (!(lo > 0) || !(double(r1) > lo)) return;
        for (long k = long(std::floor(std::log(lo) / step)), n = 0; n < kMaxLatticeCuts; ++k, ++n) {
            const float t = float(std::exp(double(k) * step));
            if (t >= r1) break;
            if (t > r0) cuts.push_back(t);
        }
    }

    void run(const Ray& r, float r0, float r1, const std::vector<float>& surfaceCuts, Scratch& sc,
             std::vector<VolumeSegment>& out) const {
        const std::size_t lightCount = geometry.size();
        // Density changes and surfaces cut the medium interval.
        sc.runCuts.clear();
        for (float b : sc.breaks)
            if (b > r0 && b < r1) sc.runCuts.push_back(b);
        for (float c : surfaceCuts)
            if (c > r0 && c < r1) sc.runCuts.push_back(c);
        sortUnique(sc.runCuts);
        // Every part appended below is ascending: merged in, not sorted.
        sc.cuts.assign(1, r0);
        sc.cuts.insert(sc.cuts.end(), sc.runCuts.begin(), sc.runCuts.end());
        sc.cuts.push_back(r1);
        const bool march = options.method == VolumeMethod::RayMarch;
        sc.pieces.clear();
        sc.pieceAt.assign(lightCount + 1, 0);
        if (!march)
            for (std::size_t j = 0; j < lightCount; ++j) {
                sc.pieceAt[j] = sc.pieces.size();
                buildPieces(j, r, r0, r1, sc.runCuts, sc, sc.pieces);
                const std::size_t from = sc.cuts.size();
                for (std::size_t p = sc.pieceAt[j]; p < sc.pieces.size(); ++p)
                    sc.cuts.push_back(sc.pieces[p].t0);
                mergeTail(sc.cuts, from, sc.merged);
            }
        sc.pieceAt[lightCount] = sc.pieces.size();
        if (options.depthRatio > 0) {
            const std::size_t from = sc.cuts.size();
            depthLattice(r0, r1, sc.cuts);
            mergeTail(sc.cuts, from, sc.merged);
        }
        sc.cuts.erase(std::unique(sc.cuts.begin(), sc.cuts.end()), sc.cuts.end());

        const float h = (r1 - r0) / float(std::max(1, options.steps));
        sc.cursor.assign(sc.pieceAt.begin(), sc.pieceAt.end() - 1);
        for (std::size_t i = 0; i + 1 < sc.cuts.size(); ++i) {
            const float s0 = sc.cuts[i], s1 = sc.cuts[i + 1];
            if (!(s1 > s0)) continue;
            const float mid = 0.5f * (s0 + s1);
            const Density den = densityAt(mid, sc);
            glm::vec3 color(0);
            for (std::size_t j = 0; j < lightCount && den.count > 0; ++j) {
                if (march) {
                    color += this->march(j, r, den, s0, s1, r0, h);
                    continue;
                }
                std::size_t& p = sc.cursor[j];
                while (p + 1 < sc.pieceAt[j + 1] && sc.pieces[p].t1 <= mid) ++p;
                if (p >= sc.pieceAt[j + 1]) continue;
                const Piece& piece = sc.pieces[p];
                if (piece.varying)
                    color += this->march(j, r, den, s0, s1, r0, h);
                else if (piece.visibility > 0)
                    color += piece.visibility * lit(j, r, den, s0, s1, sc);
            }
            VolumeSegment seg;
            seg.tFront = s0, seg.tBack = s1;
            const glm::vec3 tau = den.sigmaT * (r.len * (s1 - s0));
            seg.opticalDepth = tau;
            seg.transmittance = expNeg(tau);
            // the alpha of the most transparent channel; the rest is folded (integrate())
            seg.alpha = float(-std::expm1(-double(std::min({tau.x, tau.y, tau.z}))));
            seg.color = color;
            float densest = -1;
            for (int k = 0; k < den.count; ++k) {
                const float s = glm::dot(kLuma, media[std::size_t(den.media[k])].sigmaT);
                if (s > densest) densest = s, seg.medium = std::uint32_t(den.media[k]);
            }
            if (den.count > 0) out.push_back(seg);
        }
    }
};

VolumeIntegrator::VolumeIntegrator(const Scene& scene, const LightSet& lights,
                                   const RayTracer& tracer, const VolumeOptions& options)
    : impl_(std::make_unique<Impl>(scene, lights, tracer, options)) {
    if (options.steps < 1 || options.coarseSteps < 1 || options.quadratureOrder < 1 ||
        options.quadratureOrder > 64)
        throw deep::Error("volume options: steps and coarse steps must be at least 1, the "
                          "quadrature order in [1, 64]");
    if (!(options.depthRatio >= 0 && options.depthRatio <= 100))
        throw deep::Error("volume options: the depth ratio must be in [0, 100]");
    for (const Medium& m : scene.media) {
        const std::string where = scene.path + ": medium \"" + m.name + "\": ";
        for (int c = 0; c < 3; ++c)
            if (!(m.scattering[c] >= 0) || !(m.absorption[c] >= 0) ||
                !std::isfinite(m.scattering[c] + m.absorption[c]))
                throw deep::Error(where + "scattering and absorption must be finite and >= 0");
        if (!(std::abs(m.g) < 1)) throw deep::Error(where + "g must be in (-1, 1)");
        if (std::abs(glm::determinant(glm::dmat3(m.transform))) < 1e-12)
            throw deep::Error(where + "singular transform");
        if (m.shape == ShapeKind::Sphere ? !(m.radius > 0)
                                         : !(m.size.x > 0 && m.size.y > 0 && m.size.z > 0))
            throw deep::Error(where + "size must be positive");
        if (m.shape != ShapeKind::Sphere && m.shape != ShapeKind::Box)
            throw deep::Error(where + "a medium is a box or a sphere");
        const float g = float(m.g);
        impl_->media.push_back({MediumRegion(m), glm::vec3(m.scattering),
                                glm::vec3(m.scattering + m.absorption), g, (1 - g * g) / (4 * kPi),
                                1 + g * g, 2 * g});
    }
    for (const Object& o : scene.objects)
        impl_->translucentOccluders = impl_->translucentOccluders || o.material.opacity < 1.0;
    for (const Light& l : scene.lights) {
        // The frame of LightSet's constructor (lights.cpp), for the texture's cells.
        LightGeometry g;
        g.kind = l.kind;
        g.position = glm::vec3(l.position);
        g.axis = glm::normalize(glm::vec3(l.direction));
        const glm::vec3 helper =
            std::abs(g.axis.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        g.right = glm::normalize(glm::cross(g.axis, helper));
        g.up = glm::cross(g.right, g.axis);
        const float outer = glm::radians(float(l.coneAngleDegrees));
        g.cosOuter = std::cos(outer);
        g.cosInner = std::cos(outer - glm::radians(float(l.falloffDegrees)));
        g.tanCone = std::tan(outer);
        g.shadows = l.shadows;
        g.active = l.intensity > 0 && l.color != glm::dvec3(0);
        g.power = glm::vec3(l.color) * float(l.intensity);
        g.edgeScale = g.cosInner > g.cosOuter ? 1 / (g.cosInner - g.cosOuter) : 0.0f;
        g.texScale = 0.5f / g.tanCone;
        if (l.kind == LightKind::Spot && !l.texture.empty()) {
            g.texture = LookupImage(l.texture);
            const LookupImage& image = g.texture;
            const int w = image.width(), h = image.height();
            std::vector<glm::vec3> texel(std::size_t(w) * std::size_t(h));
            float peak = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const glm::vec3 c = image.lookup((x + 0.5f) / w, (y + 0.5f) / h, false);
                    texel[std::size_t(y) * std::size_t(w) + std::size_t(x)] = c;
                    peak = std::max({peak, c.x, c.y, c.z});
                }
            // Texel centres looked up through float rounding pick up ~1e-5 of a neighbour.
            const float tol = 1e-4f * peak;
            auto at = [&](int x, int y) {
                return texel[std::size_t(std::clamp(y, 0, h - 1)) * std::size_t(w) +
                             std::size_t(std::clamp(x, 0, w - 1))];
            };
            auto same = [&](const glm::vec3& a, const glm::vec3& b) {
                const glm::vec3 d = glm::abs(a - b);
                return std::max({d.x, d.y, d.z}) <= tol;
            };
            g.texWidth = w, g.texHeight = h;
            // textureCuts' line slopes, the same expression as it had in place
            auto slopes = [&](int n, float size, float sign, std::vector<float>& out) {
                for (int k = 0; k < n; ++k)
                    out.push_back(sign * ((2 * k + 1) / size - 1) * g.tanCone);
            };
            slopes(w, float(w), 1.0f, g.lineX);
            slopes(h, float(h), -1.0f, g.lineY);
            g.constantCell.assign(std::size_t(w + 1) * std::size_t(h + 1), 0);
            for (int iy = -1; iy < h; ++iy)
                for (int ix = -1; ix < w; ++ix) {
                    const glm::vec3 c = at(ix, iy);
                    g.constantCell[std::size_t(iy + 1) * std::size_t(w + 1) + std::size_t(ix + 1)] =
                        same(c, at(ix + 1, iy)) && same(c, at(ix, iy + 1)) &&
                        same(c, at(ix + 1, iy + 1));
                }
        }
        impl_->geometry.push_back(std::move(g));
    }
    if (impl_->geometry.size() != lights.size())
        throw deep::Error("volume: the light set was not built from this scene");
}

VolumeIntegrator::~VolumeIntegrator() = default;

bool VolumeIntegrator::empty() const {
    return impl_->media.empty();
}

const VolumeOptions& VolumeIntegrator::options() const {
    return impl_->options;
}

void VolumeIntegrator::integrate(const glm::vec3& origin, const glm::vec3& direction, float tNear,
                                 float tFar, float time, const std::vector<float>& surfaceCuts,
                                 std::vector<VolumeSegment>& out, VolumeStats* stats) const {
    out.clear();
    const Impl& im = *impl_;
    const float len = glm::length(direction);
    if (im.media.empty() || !(len > 0) || !std::isfinite(len) || !(tFar > tNear)) return;
    thread_local Scratch sc;
    const Impl::Ray r{origin, direction, direction / len, len, time, stats};
    sc.intervals.clear();
    sc.breaks.clear();
    for (std::size_t m = 0; m < im.media.size(); ++m) {
        float a, b;
        if (!im.media[m].region.intersect(origin, direction, a, b)) continue;
        a = std::max(a, tNear), b = std::min(b, tFar);
        if (!(b > a)) continue;
        sc.intervals.push_back({a, b, int(m)});
        sc.breaks.push_back(a), sc.breaks.push_back(b);
    }
    if (sc.intervals.empty()) return;
    sortUnique(sc.breaks);
    // Medium intervals: maximal runs of elementary intervals with some medium present.
    float runStart = NAN;
    for (std::size_t i = 0; i + 1 < sc.breaks.size(); ++i) {
        const float mid = 0.5f * (sc.breaks[i] + sc.breaks[i + 1]);
        bool inside = false;
        for (const Scratch::Interval& iv : sc.intervals)
            inside = inside || (iv.t0 <= mid && mid <= iv.t1);
        if (inside && std::isnan(runStart)) runStart = sc.breaks[i];
        if (!inside && !std::isnan(runStart)) {
            im.run(r, runStart, sc.breaks[i], surfaceCuts, sc, out);
            runStart = NAN;
        }
    }
    if (!std::isnan(runStart)) im.run(r, runStart, sc.breaks.back(), surfaceCuts, sc, out);
    // Fold each channel's extinction beyond the alpha into what lies behind: exp(-excess) <= 1.
    glm::dvec3 excess(0);
    for (VolumeSegment& seg : out) {
        const glm::dvec3 tau(seg.opticalDepth);
        if (im.options.foldChromatic) seg.color *= glm::vec3(glm::exp(-excess));
        excess += tau - std::min({tau.x, tau.y, tau.z});
        seg.behind = im.options.foldChromatic ? glm::vec3(glm::exp(-excess)) : glm::vec3(1);
    }
}

} // namespace render
