// Geometry the volume integrator needs in closed form: where a ray is inside a medium's box or
// sphere (any affine transform, through its inverse), and where it is inside a spotlight's cone.
// Ray parameters are those of the ray as given (the direction need not be unit); an affine map
// keeps them, so object-space and world-space parameters agree.
#pragma once

#include "scene.h"

#include <glm/glm.hpp>

namespace render {

/// A medium's region: a box (size centred on the origin) or a sphere, in object space.
class MediumRegion {
public:
    explicit MediumRegion(const Medium& medium);
    /// The parameter range [tIn, tOut] of o + t d inside the region (tIn may be negative);
    /// false when the line misses it or d is zero.
    bool intersect(const glm::vec3& o, const glm::vec3& d, float& tIn, float& tOut) const;
    /// Length of the part of the segment p + s u, s in [0, sMax] (u unit, sMax may be
    /// infinite), inside the region, in the units of s.
    float chord(const glm::vec3& p, const glm::vec3& u, float sMax) const;

private:
    ShapeKind kind_;
    glm::mat4 worldToObject_;
    // worldToObject_ is a translation only (its 3x3 exactly the identity, last row 0 0 0 1):
    // then the matrix product is p + shift_ and d, with the same bits but the sign of a zero.
    bool translationOnly_ = false;
    glm::vec3 shift_{0};
    glm::vec3 half_;
    float radius_;
};

/// Up to two parameter intervals of o + t d, within [lo, hi], inside the forward nappe of the
/// cone with apex `apex`, unit `axis` and half-angle cosine `cosAngle` (points p with
/// dot(p - apex, axis) > cosAngle |p - apex|). Returns their count; intervals are in order.
int coneIntervals(const glm::vec3& apex, const glm::vec3& axis, float cosAngle, const glm::vec3& o,
                  const glm::vec3& d, float lo, float hi, float out[4]);

/// Roots of a t^2 + b t + c = 0 in increasing order (numerically stable form); returns the count
/// (0, 1 or 2; a == 0 is the linear case).
int solveQuadratic(double a, double b, double c, double roots[2]);

} // namespace render
