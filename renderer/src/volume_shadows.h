// Shadow volumes of the scene's surfaces, intersected with a ray in closed form: where along
// o + t d a shadow ray towards a light would cross each occluder. The shadow region of a convex
// occluder (a triangle, a sphere, a disk) from a point light, {L + s (b - L): b in the occluder,
// s >= 1}, is convex, so a ray meets it in one interval; from a directional light it is the
// occluder swept along the light's travel. Triangles clip the ray against four planes (the
// triangle's and one through the light and each edge); spheres and disks test the midpoints
// between the roots of their boundary quadrics (tangent cone or cylinder, the sphere, the disk's
// plane and rim cone) with the exact segment test.
//
// A mesh's triangles are tested only where the ray crosses the shadow of its bounding sphere.
// Objects with more than `maxTriangles` triangles are not traced triangle by triangle: their
// bounding box's shadow stands for them, flagged inexact (visibility inside it must be sampled).
// Moving objects are taken at the ray's time (linear motion, as Embree moves them).
#pragma once

#include "scene.h"
#include "world_geometry.h"

#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace render {

struct ShadowLight {
    bool directional = false;
    glm::vec3 position{0}; ///< point and spot lights
    glm::vec3 travel{0};   ///< directional: unit direction the light travels
};

struct ShadowInterval {
    float t0, t1;
    float transmittance; ///< 1 - opacity of the occluder
    bool exact;          ///< false: a bounding box's shadow (the occluder is somewhere inside)
};

class ShadowVolumes {
public:
    ShadowVolumes(const Scene& scene, const std::vector<ObjectGeometry>& geometry,
                  std::size_t maxTriangles = 512);
    /// Appends the intervals within [lo, hi] of o + t d inside each occluder's shadow from
    /// `light`, at frame time `time01` in [0, 1]. Unordered; intervals of different occluders
    /// may overlap.
    void intervals(const ShadowLight& light, const glm::vec3& o, const glm::vec3& d, float lo,
                   float hi, float time01, std::vector<ShadowInterval>& out) const;
    std::size_t triangleCount() const;

private:
    struct Caster {
        ShapeKind kind;
        bool moving = false, exact = true;
        float transmittance = 0;
        std::array<std::vector<glm::vec3>, 2> triangles; // 3 vertices each, open and close
        std::array<glm::vec3, 2> centre{}, normal{};
        std::array<float, 2> radius{};
        glm::vec3 boundCentre{0}; // meshes: a sphere holding every triangle over the shutter,
        float boundRadius = 0;    // whose shadow culls the triangles' tests
    };
    std::vector<Caster> casters_;
};

} // namespace render
