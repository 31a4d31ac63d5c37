#include "volume_geometry.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace render {

MediumRegion::MediumRegion(const Medium& medium)
    : kind_(medium.shape), worldToObject_(glm::inverse(medium.transform)),
      half_(glm::vec3(medium.size) * 0.5f), radius_(float(medium.radius)) {
    const glm::mat4& m = worldToObject_;
    // Boxes only: a sphere's quadratic takes the sign of a zero coefficient (solveQuadratic).
    translationOnly_ = kind_ == ShapeKind::Box && m[0] == glm::vec4(1, 0, 0, 0) &&
                       m[1] == glm::vec4(0, 1, 0, 0) && m[2] == glm::vec4(0, 0, 1, 0) &&
                       m[3].w == 1.0f;
    shift_ = glm::vec3(m[3]);
}

int solveQuadratic(double a, double b, double c, double roots[2]) {
    if (a == 0) {
        if (b == 0) return 0;
        roots[0] = -c / b;
        return 1;
    }
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return 0;
    // q has the sign of b so that no root loses its digits to cancellation.
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    double r0 = q / a, r1 = q != 0 ? c / q : r0;
    if (r0 > r1) std::swap(r0, r1);
    roots[0] = r0, roots[1] = r1;
    return 2;
}

bool MediumRegion::intersect(const glm::vec3& o, const glm::vec3& d, float& tIn,
                             float& tOut) const {
    // The general product adds only zeros to these terms when the map is a translation, so for
    // finite o and d the two differ at most in the sign of a zero, which nothing below tells
    // apart.
    const glm::vec3 po =
        translationOnly_ ? o + shift_ : glm::vec3(worldToObject_ * glm::vec4(o, 1.0f));
    const glm::vec3 pd = translationOnly_ ? d : glm::vec3(worldToObject_ * glm::vec4(d, 0.0f));
    if (kind_ == ShapeKind::Sphere) {
        double r[2];
        const int n = solveQuadratic(glm::dot(pd, pd), 2.0 * glm::dot(po, pd),
                                     double(glm::dot(po, po)) - double(radius_) * radius_, r);
        if (n < 2 || !(r[1] > r[0])) return false;
        tIn = float(r[0]), tOut = float(r[1]);
        return true;
    }
    float lo = -HUGE_VALF, hi = HUGE_VALF;
    for (int k = 0; k < 3; ++k) {
        if (pd[k] == 0) {
            if (std::abs(po[k]) > half_[k]) return false;
            continue;
        }
        const float inv = 1.0f / pd[k];
        float a = (-half_[k] - po[k]) * inv, b = (half_[k] - po[k]) * inv;
        if (a > b) std::swap(a, b);
        lo = std::max(lo, a), hi = std::min(hi, b);
    }
    if (!(hi > lo)) return false;
    tIn = lo, tOut = hi;
    return true;
}

float MediumRegion::chord(const glm::vec3& p, const glm::vec3& u, float sMax) const {
    float a, b;
    if (!intersect(p, u, a, b)) return 0.0f;
    a = std::max(a, 0.0f), b = std::min(b, sMax);
    return b > a ? b - a : 0.0f;
}

int coneIntervals(const glm::vec3& apex, const glm::vec3& axis, float cosAngle, const glm::vec3& o,
                  const glm::vec3& d, float lo, float hi, float out[4]) {
    if (!(hi > lo)) return 0;
    // (axis . (w + t d))^2 - cos^2 |w + t d|^2 changes sign only at the double cone's surface.
    const glm::dvec3 w = glm::dvec3(o) - glm::dvec3(apex), dd(d), ax(axis);
    const double c2 = double(cosAngle) * cosAngle;
    const double aw = glm::dot(ax, w), ad = glm::dot(ax, dd);
    double roots[2];
    const int n =
        solveQuadratic(ad * ad - c2 * glm::dot(dd, dd), 2 * (aw * ad - c2 * glm::dot(w, dd)),
                       aw * aw - c2 * glm::dot(w, w), roots);
    float cuts[4] = {lo, 0, 0, 0};
    int count = 1;
    for (int i = 0; i < n; ++i)
        if (roots[i] > lo && roots[i] < hi) cuts[count++] = float(roots[i]);
    cuts[count++] = hi;
    auto inside = [&](double t) {
        const glm::dvec3 p = w + t * dd;
        return glm::dot(ax, p) > double(cosAngle) * glm::length(p);
    };
    int m = 0;
    for (int i = 0; i + 1 < count; ++i) {
        if (!(cuts[i + 1] > cuts[i]) || !inside(0.5 * (double(cuts[i]) + cuts[i + 1]))) continue;
        if (m > 0 && out[2 * m - 1] == cuts[i])
            out[2 * m - 1] = cuts[i + 1]; // adjacent pieces join
        else
            out[2 * m] = cuts[i], out[2 * m + 1] = cuts[i + 1], ++m;
    }
    return m;
}

} // namespace render
