#include "volume_shadows.h"

#include "volume_geometry.h"

#include <algorithm>
#include <cmath>

namespace render {
namespace {

using dvec3 = glm::dvec3;

// The ray's parameters where it is on the non-negative side of dot(m, p - q) >= 0, clipped into
// [lo, hi]; false when empty.
bool clip(const dvec3& m, const dvec3& q, const dvec3& o, const dvec3& d, double& lo, double& hi) {
    const double g0 = glm::dot(m, o - q), g1 = glm::dot(m, d);
    if (g1 == 0) return g0 >= 0;
    const double t = -g0 / g1;
    if (g1 > 0)
        lo = std::max(lo, t);
    else
        hi = std::min(hi, t);
    return hi > lo;
}

bool triangleShadow(const ShadowLight& l, const dvec3& v0, const dvec3& v1, const dvec3& v2,
                    const dvec3& o, const dvec3& d, double& lo, double& hi) {
    const dvec3 n = glm::cross(v1 - v0, v2 - v0);
    const dvec3 L(l.position), a(l.travel);
    // the far side of the triangle's plane as seen from the light
    const double side = l.directional ? glm::dot(n, a) : -glm::dot(n, L - v0);
    if (side == 0) return false;
    if (!clip(side > 0 ? n : -n, v0, o, d, lo, hi)) return false;
    const dvec3 v[3] = {v0, v1, v2};
    for (int e = 0; e < 3; ++e) {
        const dvec3 &p = v[e], &q = v[(e + 1) % 3], &r = v[(e + 2) % 3];
        dvec3 m = l.directional ? glm::cross(q - p, a) : glm::cross(p - L, q - L);
        const dvec3 at = l.directional ? p : L;
        if (glm::dot(m, r - at) < 0) m = -m;
        if (!clip(m, at, o, d, lo, hi)) return false;
    }
    return true;
}

// The convex shadow of a sphere or disk: the sub-intervals between candidate roots where the
// exact predicate holds (joined; convexity makes them one, rounding aside).
template <class Inside>
void candidatesToIntervals(std::vector<double>& roots, double lo, double hi, Inside&& inside,
                           float transmittance, std::vector<ShadowInterval>& out) {
    for (double& r : roots) r = std::clamp(r, lo, hi);
    roots.push_back(lo), roots.push_back(hi);
    std::sort(roots.begin(), roots.end());
    bool open = false;
    double start = 0, end = 0;
    for (std::size_t i = 0; i + 1 < roots.size(); ++i) {
        const double a = roots[i], b = roots[i + 1];
        if (!(b > a)) continue;
        if (inside(0.5 * (a + b))) {
            if (!open) start = a, open = true;
            end = b;
        } else if (open) {
            out.push_back({float(start), float(end), transmittance, true});
            open = false;
        }
    }
    if (open) out.push_back({float(start), float(end), transmittance, true});
}

void addRoots(double a, double b, double c, std::vector<double>& roots) {
    double r[2];
    const int n = solveQuadratic(a, b, c, r);
    for (int i = 0; i < n; ++i)
        if (std::isfinite(r[i])) roots.push_back(r[i]);
}

void sphereShadow(const ShadowLight& l, const dvec3& c, double R, const dvec3& o, const dvec3& d,
                  double lo, double hi, float transmittance, std::vector<ShadowInterval>& out) {
    const double R2 = R * R;
    if (!l.directional && glm::dot(dvec3(l.position) - c, dvec3(l.position) - c) <= R2) {
        out.push_back({float(lo), float(hi), transmittance, true}); // the light is inside
        return;
    }
    thread_local std::vector<double> roots;
    roots.clear();
    const dvec3 w = o - c;
    addRoots(glm::dot(d, d), 2 * glm::dot(w, d), glm::dot(w, w) - R2, roots); // the sphere
    const dvec3 a(l.travel), L(l.position);
    if (l.directional) { // the cylinder around the travel direction
        const dvec3 wp = w - a * glm::dot(w, a), dp = d - a * glm::dot(d, a);
        addRoots(glm::dot(dp, dp), 2 * glm::dot(wp, dp), glm::dot(wp, wp) - R2, roots);
    } else { // the tangent cone from the light
        const dvec3 axis = c - L;
        const double D2 = glm::dot(axis, axis);
        const dvec3 u = axis / std::sqrt(D2), wl = o - L;
        const double cos2 = 1 - R2 / D2, uw = glm::dot(u, wl), ud = glm::dot(u, d);
        addRoots(ud * ud - cos2 * glm::dot(d, d), 2 * (uw * ud - cos2 * glm::dot(wl, d)),
                 uw * uw - cos2 * glm::dot(wl, wl), roots);
    }
    auto inside = [&](double t) {
        const dvec3 p = o + t * d, pc = c - p;
        if (glm::dot(pc, pc) <= R2) return true;
        // closest point to the centre on the path from p towards the light
        const dvec3 toward = l.directional ? -a : L - p;
        const double len2 = glm::dot(toward, toward);
        double s = glm::dot(pc, toward) / len2;
        s = l.directional ? std::max(0.0, s) : std::clamp(s, 0.0, 1.0);
        const dvec3 q = p + s * toward - c;
        return glm::dot(q, q) <= R2;
    };
    candidatesToIntervals(roots, lo, hi, inside, transmittance, out);
}

void diskShadow(const ShadowLight& l, const dvec3& c, const dvec3& n, double R, const dvec3& o,
                const dvec3& d, double lo, double hi, float transmittance,
                std::vector<ShadowInterval>& out) {
    const double R2 = R * R;
    const dvec3 a(l.travel), L(l.position);
    thread_local std::vector<double> roots;
    roots.clear();
    const double k1 = glm::dot(n, d);
    if (k1 != 0) roots.push_back(-glm::dot(n, o - c) / k1); // the disk's plane (finite)
    if (l.directional) {
        const double na = glm::dot(n, a);
        if (na == 0) return;
        // q(t) = p(t) - a dot(n, p(t) - c) / dot(n, a): the point of the disk's plane upstream
        const dvec3 q0 = (o - c) - a * (glm::dot(n, o - c) / na), q1 = d - a * (k1 / na);
        addRoots(glm::dot(q1, q1), 2 * glm::dot(q0, q1), glm::dot(q0, q0) - R2, roots);
    } else {
        const double sl = glm::dot(n, L - c);
        if (sl == 0) return; // the light in the disk's plane
        const dvec3 e = L - c, w0 = o - L;
        const double k0 = glm::dot(n, w0);
        const dvec3 v0 = e * k0 - w0 * sl, v1 = e * k1 - d * sl;
        addRoots(glm::dot(v1, v1) - R2 * k1 * k1, 2 * (glm::dot(v0, v1) - R2 * k0 * k1),
                 glm::dot(v0, v0) - R2 * k0 * k0, roots);
    }
    auto inside = [&](double t) {
        const dvec3 p = o + t * d;
        const double sp = glm::dot(n, p - c);
        dvec3 q;
        if (l.directional) {
            const double s = sp / glm::dot(n, a); // p = q + s a
            if (!(s >= 0)) return false;
            q = p - s * a;
        } else {
            const double sl = glm::dot(n, L - c);
            if (sp * sl > 0 || sp == sl) return false; // same side as the light
            q = p + (L - p) * (sp / (sp - sl));
        }
        const dvec3 qc = q - c;
        return glm::dot(qc, qc) <= R2;
    };
    candidatesToIntervals(roots, lo, hi, inside, transmittance, out);
}

void boxTriangles(const glm::vec3& lo, const glm::vec3& hi, std::vector<glm::vec3>& out) {
    glm::vec3 p[8];
    for (int i = 0; i < 8; ++i)
        p[i] = {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads)
        out.insert(out.end(), {p[q[0]], p[q[1]], p[q[2]], p[q[0]], p[q[2]], p[q[3]]});
}

} // namespace

ShadowVolumes::ShadowVolumes(const Scene& scene, const std::vector<ObjectGeometry>& geometry,
                             std::size_t maxTriangles) {
    for (const ObjectGeometry& g : geometry) {
        const Object& obj = scene.objects[std::size_t(g.object)];
        Caster c;
        c.kind = g.kind;
        c.moving = g.moving;
        c.transmittance = float(1.0 - obj.material.opacity);
        if (c.transmittance >= 1.0f) continue; // invisible to shadow rays' product
        c.centre = g.centre, c.radius = g.radius, c.normal = g.normal;
        if (g.kind != ShapeKind::Sphere && g.kind != ShapeKind::Disk) {
            c.kind = ShapeKind::Mesh;
            std::size_t triangles = 0;
            for (const glm::uvec4& q : g.mesh.quads) triangles += q[3] == q[2] ? 1 : 2;
            if (triangles > maxTriangles) {
                // The bounding box over the shutter stands for the object: inexact.
                glm::vec3 lo(HUGE_VALF), hi(-HUGE_VALF);
                for (const auto& ps : g.mesh.positions)
                    for (const glm::vec3& p : ps) lo = glm::min(lo, p), hi = glm::max(hi, p);
                boxTriangles(lo, hi, c.triangles[0]);
                c.triangles[1] = c.triangles[0];
                c.exact = false, c.moving = false;
            } else {
                for (int k = 0; k < 2; ++k) {
                    const auto& ps = g.mesh.positions[std::size_t(k)];
                    if (ps.empty()) continue;
                    for (const glm::uvec4& q : g.mesh.quads) {
                        c.triangles[std::size_t(k)].insert(c.triangles[std::size_t(k)].end(),
                                                           {ps[q[0]], ps[q[1]], ps[q[2]]});
                        if (q[3] != q[2])
                            c.triangles[std::size_t(k)].insert(c.triangles[std::size_t(k)].end(),
                                                               {ps[q[0]], ps[q[2]], ps[q[3]]});
                    }
                }
                if (c.triangles[1].size() != c.triangles[0].size()) c.triangles[1] = c.triangles[0];
            }
        }
        if (c.kind == ShapeKind::Mesh) {
            glm::vec3 lo(HUGE_VALF), hi(-HUGE_VALF);
            for (const auto& ts : c.triangles)
                for (const glm::vec3& p : ts) lo = glm::min(lo, p), hi = glm::max(hi, p);
            c.boundCentre = 0.5f * (lo + hi);
            c.boundRadius = 0.5f * glm::length(hi - lo) * (1 + 1e-5f) + 1e-6f;
        }
        casters_.push_back(std::move(c));
    }
}

std::size_t ShadowVolumes::triangleCount() const {
    std::size_t n = 0;
    for (const Caster& c : casters_) n += c.triangles[0].size() / 3;
    return n;
}

void ShadowVolumes::intervals(const ShadowLight& light, const glm::vec3& of, const glm::vec3& df,
                              float lo, float hi, float time01,
                              std::vector<ShadowInterval>& out) const {
    if (!(hi > lo)) return;
    const dvec3 o(of), d(df);
    const double s = std::clamp(double(time01), 0.0, 1.0);
    for (const Caster& c : casters_) {
        const bool mix = c.moving && s > 0;
        if (c.kind == ShapeKind::Mesh) {
            // the bounding sphere's shadow first: most rays miss it
            thread_local std::vector<ShadowInterval> bound;
            bound.clear();
            sphereShadow(light, dvec3(c.boundCentre), c.boundRadius, o, d, lo, hi, 0, bound);
            if (bound.empty()) continue;
            double blo = hi, bhi = lo;
            for (const ShadowInterval& b : bound)
                blo = std::min(blo, double(b.t0)), bhi = std::max(bhi, double(b.t1));
            const auto& t0 = c.triangles[0];
            const auto& t1 = c.triangles[1];
            for (std::size_t i = 0; i + 2 < t0.size(); i += 3) {
                dvec3 v[3];
                for (int k = 0; k < 3; ++k)
                    v[k] = mix ? glm::mix(dvec3(t0[i + k]), dvec3(t1[i + k]), s) : dvec3(t0[i + k]);
                double a = blo, b = bhi;
                if (triangleShadow(light, v[0], v[1], v[2], o, d, a, b))
                    out.push_back({float(a), float(b), c.transmittance, c.exact});
            }
            continue;
        }
        const dvec3 centre =
            mix ? glm::mix(dvec3(c.centre[0]), dvec3(c.centre[1]), s) : dvec3(c.centre[0]);
        const double radius =
            mix ? glm::mix(double(c.radius[0]), double(c.radius[1]), s) : c.radius[0];
        if (c.kind == ShapeKind::Sphere) {
            sphereShadow(light, centre, radius, o, d, lo, hi, c.transmittance, out);
        } else {
            const dvec3 n = glm::normalize(mix ? glm::mix(dvec3(c.normal[0]), dvec3(c.normal[1]), s)
                                               : dvec3(c.normal[0]));
            diskShadow(light, centre, n, radius, o, d, lo, hi, c.transmittance, out);
        }
    }
}

} // namespace render
