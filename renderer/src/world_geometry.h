// Objects in world space at shutter open and close, in the forms both visibility modes use:
// polygon meshes (quads; a triangle repeats its last vertex), spheres and disks. The ray mode
// hands them to Embree as linear motion (two time steps); the micropolygon mode dices the same
// surfaces and moves the grid vertices linearly between the two, so both see one scene.
#pragma once

#include "scene.h"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace render {

struct PolygonMesh {
    std::array<std::vector<glm::vec3>, 2> positions; ///< [0] open, [1] close (same count)
    std::vector<glm::uvec4> quads;                   ///< triangles have quad[3] == quad[2]
};

struct ObjectGeometry {
    int object = 0; ///< index into Scene::objects
    ShapeKind kind = ShapeKind::Mesh;
    PolygonMesh mesh;                  ///< box, quad, mesh
    std::array<glm::vec3, 2> centre{}; ///< sphere, disk
    std::array<float, 2> radius{};     ///< sphere, disk
    std::array<glm::vec3, 2> normal{}; ///< disk (unit)
    std::array<glm::vec3, 2> axisU{};  ///< disk: unit in-plane axis (for dicing)
    bool moving = false;
};

/// Builds every object's world geometry (OBJ files are read here). Throws deep::Error naming the
/// scene and object for a bad mesh file or a sphere or disk under a non-uniform scale.
std::vector<ObjectGeometry> buildWorldGeometry(const Scene& scene);

/// Unit normal of quad q at time step position interpolation `time01` in [0, 1] (flat shading).
glm::vec3 quadNormal(const PolygonMesh& mesh, std::uint32_t q, float time01);

} // namespace render
