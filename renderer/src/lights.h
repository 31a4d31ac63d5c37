// Lights as the shader sees them: point, spot (cone, soft edge, an image projected through the
// cone) and directional lights, and the environment (constant or a lat-long image). Images are
// read once with OpenImageIO and looked up bilinearly.
#pragma once

#include "scene.h"
#include "sh_lighting.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>

#include <vector>

namespace render {

/// An RGB float image, looked up with bilinear filtering.
class LookupImage {
public:
    LookupImage() = default;
    /// Reads `path` (any format OpenImageIO reads). Throws deep::Error naming the file.
    explicit LookupImage(const std::string& path);
    bool empty() const { return width_ == 0; }
    int width() const { return width_; }
    int height() const { return height_; }
    /// (u, v) in [0, 1], v = 0 at the top row; u wraps when `wrapU`, else clamps.
    glm::vec3 lookup(float u, float v, bool wrapU) const;
    /// lookup(u, v, false), inline for inner loops; the image must not be empty.
    glm::vec3 lookupClamped(float u, float v) const {
        float x = u * float(width_) - 0.5f, y = v * float(height_) - 0.5f;
        if (!std::isfinite(x) || !std::isfinite(y)) return glm::vec3(0);
        x = std::clamp(x, 0.0f, float(width_ - 1)), y = std::clamp(y, 0.0f, float(height_ - 1));
        const int x0 = int(x), y0 = int(y); // x, y >= 0: truncation is the floor
        const int x1 = std::min(x0 + 1, width_ - 1), y1 = std::min(y0 + 1, height_ - 1);
        const float fx = x - float(x0), fy = y - float(y0);
        const glm::vec3* row0 = &texels_[std::size_t(y0) * std::size_t(width_)];
        const glm::vec3* row1 = &texels_[std::size_t(y1) * std::size_t(width_)];
        return (1 - fy) * ((1 - fx) * row0[x0] + fx * row0[x1]) +
               fy * ((1 - fx) * row1[x0] + fx * row1[x1]);
    }
    /// The image made from this one: for each output direction of a lat-long map, the cosine-
    /// weighted mean radiance of the hemisphere around it (what a white Lambert surface reflects).
    LookupImage cosineConvolved(int width, int height) const;

private:
    int width_ = 0, height_ = 0;
    std::vector<glm::vec3> texels_;
};

/// Light arriving at a point from one light, before shadowing and the cosine.
struct LightSample {
    glm::vec3 toLight{0};  ///< unit
    float distance = 0;    ///< to the light (infinite for directional)
    glm::vec3 radiance{0}; ///< irradiance on a surface facing the light
    bool shadows = true;
};

class LightSet {
public:
    explicit LightSet(const Scene& scene);
    std::size_t size() const { return lights_.size(); }
    /// False when light `i` does not reach p (outside a spot's cone, zero intensity).
    bool sample(std::size_t i, const glm::vec3& p, LightSample& out) const;
    /// A direction leaving light `i` for the unit-square point (u1, u2), uniform over the solid
    /// angle it emits into (the sphere for a point light, the cone for a spot), with that solid
    /// angle; false for directional lights, which have no position.
    bool emit(std::size_t i, float u1, float u2, glm::vec3& origin, glm::vec3& direction,
              float& solidAngle) const;
    /// For directional light `i`: a ray of its light crossing the disk of `radius` about
    /// `centre` perpendicular to its travel direction at the unit-square point (u1, u2), uniform
    /// over the disk's area (r = radius * sqrt(u1), angle 2 pi u2), starting outside the sphere of
    /// that radius; `area` receives the disk's. False for point and spot lights.
    bool emitParallel(std::size_t i, float u1, float u2, const glm::vec3& centre, float radius,
                      glm::vec3& origin, glm::vec3& direction, float& area) const;

    bool hasEnvironment() const { return environment_; }
    /// Radiance arriving from direction `d` (unit, towards the environment).
    glm::vec3 environmentRadiance(const glm::vec3& d) const;
    /// (1/pi) * integral of radiance * cos over the hemisphere around n: a white Lambert
    /// surface's outgoing radiance, unshadowed.
    glm::vec3 environmentDiffuse(const glm::vec3& n) const;
    /// Radiance for the specular lobe around reflection direction r: exact for a constant
    /// environment; for images a blend of the sharp and the cosine-convolved map by roughness.
    glm::vec3 environmentSpecular(const glm::vec3& r, float roughness) const;
    /// Projects the environment to spherical harmonics (a constant exactly, an image on its own
    /// texel grid, at most 1024x512); environmentDiffuseSh reads them.
    void projectEnvironmentToSh();
    /// environmentDiffuse from the projection (zero before projectEnvironmentToSh).
    glm::vec3 environmentDiffuseSh(const glm::vec3& n) const { return shDiffuse(sh_, n); }
    const ShCoefficients& environmentSh() const { return sh_; }

    /// Lat-long mapping: u = 0.5 + atan2(d.x, -d.z) / 2pi, v = acos(d.y) / pi (+Y up, v = 0 top).
    static glm::vec2 latLong(const glm::vec3& d);

private:
    struct Entry {
        Light light;
        glm::vec3 position, axis, right, up;
        float cosOuter, cosInner, tanCone;
        LookupImage texture;
    };
    std::vector<Entry> lights_;
    bool environment_ = false;
    glm::vec3 environmentColor_{0};
    LookupImage environmentMap_, environmentConvolved_;
    ShCoefficients sh_{};
};

} // namespace render
