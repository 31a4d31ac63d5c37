// Embree scene of the world geometry and the two queries the renderer needs: every hit along a
// ray (the deep image keeps hidden surfaces), and the nearest hit (Embree's own throughput bound).
#pragma once

#include "world_geometry.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace render {

struct SurfaceHit {
    float t = 0;     ///< ray parameter (== depth for the camera's rays)
    int object = -1; ///< Scene::objects index
    std::uint32_t primitive = 0;
    glm::vec3 normal{0}; ///< unit geometric normal, at the ray's time
};

class RayTracer {
public:
    /// Builds the Embree scene (two time steps for moving objects). Throws deep::Error.
    explicit RayTracer(const std::vector<ObjectGeometry>& geometry);
    ~RayTracer();
    RayTracer(const RayTracer&) = delete;
    RayTracer& operator=(const RayTracer&) = delete;

    /// Every surface crossing of the ray with tNear <= t <= tFar at time01 in [0, 1] (0 = the
    /// objects' "transform", 1 = their "motion"), sorted by t, at most `maxHits` (the nearest
    /// ones), into `hits` (cleared first). Crossings of one object within a relative 1e-6 in t
    /// (a ray through a shared edge) count once. Returns the number of hits found before the
    /// cap (so a caller can tell that it truncated).
    std::size_t allHits(const glm::vec3& origin, const glm::vec3& direction, float tNear,
                        float tFar, float time01, std::size_t maxHits,
                        std::vector<SurfaceHit>& hits) const;

    /// The nearest hit only (Embree's fastest query), false when the ray misses.
    bool nearestHit(const glm::vec3& origin, const glm::vec3& direction, float tNear, float tFar,
                    float time01, SurfaceHit& hit) const;

    /// A sphere holding every surface over the shutter (around Embree's bounding boxes of the
    /// scene at times 0 and 1); false, leaving the arguments alone, for a scene without geometry.
    bool boundingSphere(glm::vec3& centre, float& radius) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace render
