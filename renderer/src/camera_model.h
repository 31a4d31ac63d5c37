// The camera as the renderer uses it: raster <-> world, for rays (ray mode) and projection
// (micropolygon mode), with the same thin-lens model in both.
//
// Raster coordinates: x right, y down, pixel (x, y) covers [x, x+1) x [y, y+1) (the EXR pixel
// grid). Depth is distance along the view axis from the camera plane, the deep image's Z.
// A ray's direction has a view-axis component of 1, so the ray parameter t of a hit is its depth.
#pragma once

#include "scene.h"

#include <glm/glm.hpp>

namespace render {

struct Ray {
    glm::vec3 origin;
    glm::vec3 direction; ///< dot(direction, forward) == 1
};

class CameraModel {
public:
    explicit CameraModel(const Camera& camera);

    /// The ray through raster point (x, y) from lens point (lensX, lensY) on the unit disk.
    Ray ray(float x, float y, float lensX, float lensY) const;

    /// Projects world point p seen from lens point (lensX, lensY) on the unit disk: raster x, y
    /// and depth (<= 0 when p is behind the camera plane; x, y are then meaningless).
    glm::vec3 project(const glm::vec3& p, float lensX, float lensY) const;

    /// What project() computes of a world point before the lens point enters: its pinhole
    /// screen position, its lens factor (1/F - 1/z) and its depth. atLens() then gives
    /// project()'s result bit for bit, for a point seen through many lens points.
    struct LensPoint {
        float sx, sy, k, z;
    };
    LensPoint lensPoint(const glm::vec3& p) const;
    glm::vec3 atLens(const LensPoint& q, float lensX, float lensY) const;

    /// Depth of a world point.
    float depth(const glm::vec3& p) const { return glm::dot(p - origin_, forward_); }

    /// Radius of the circle of confusion in pixels for a point at `depth` (0 for a pinhole).
    float confusionRadiusPixels(float depth) const;

    /// Whether the lens point moves rays and projections (false: a pinhole, lens points unused).
    bool hasLens() const { return lensRadius_ != 0.0f; }
    /// How far (pixels) a point at `depth` moves on the raster, in x, per unit of lensX (and
    /// against y per unit of lensY): project()'s lens term (0 for a pinhole).
    float lensShiftPixels(float depth) const {
        return lensRadius_ * (invFocus_ - 1.0f / depth) * pixelsPerUnit_;
    }
    /// Pixels per unit of the screen plane at depth 1 (raster scale).
    float pixelsPerScreenUnit() const { return pixelsPerUnit_; }
    const glm::vec3& origin() const { return origin_; }
    const glm::vec3& forward() const { return forward_; }
    const Camera& camera() const { return camera_; }

private:
    Camera camera_;
    glm::vec3 origin_, right_, up_, forward_;
    float pixelsPerUnit_ = 1; // raster pixels per screen unit (screen = camera x/z, y/z)
    float centreX_ = 0, centreY_ = 0;
    float lensRadius_ = 0, invFocus_ = 0;
};

// Inline: the micropolygon mode projects every corner of a micropolygon at each sample's time.
inline CameraModel::LensPoint CameraModel::lensPoint(const glm::vec3& p) const {
    const glm::vec3 d = p - origin_;
    const float z = glm::dot(d, forward_);
    const float inv = 1.0f / z;
    // A point at depth z seen from lens offset L lands at p/z + L (1/F - 1/z) on the screen.
    return {glm::dot(d, right_) * inv, glm::dot(d, up_) * inv, invFocus_ - inv, z};
}

inline glm::vec3 CameraModel::atLens(const LensPoint& q, float lensX, float lensY) const {
    float sx = q.sx, sy = q.sy;
    if (lensRadius_ != 0.0f) {
        sx += lensX * lensRadius_ * q.k;
        sy += lensY * lensRadius_ * q.k;
    }
    return {centreX_ + sx * pixelsPerUnit_, centreY_ - sy * pixelsPerUnit_, q.z};
}

inline glm::vec3 CameraModel::project(const glm::vec3& p, float lensX, float lensY) const {
    return atLens(lensPoint(p), lensX, lensY);
}

} // namespace render
