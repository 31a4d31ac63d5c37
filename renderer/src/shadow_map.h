// Shadow maps: per light, the distance to the nearest surface seen from the light, looked up
// with a bias and 2x2 percentage-closer filtering. The cheap alternative to a shadow ray per
// shading point (the micropolygon renderer's classic choice); measured in docs/results/shadows.md.
//
// Maps are filled by casting one ray per texel from the light with Embree (the same depths a
// rasterizer would store) at shutter open: spot lights get one perspective map over their cone,
// point lights a cube of six, directional lights an orthographic map over the scene's bounds.
// Surfaces are opaque in a map (no transmittance through translucent occluders).
#pragma once

#include "ray_tracer.h"
#include "scene.h"

#include <glm/glm.hpp>

#include <vector>

namespace render {

class ShadowMaps {
public:
    /// `resolution` texels a side; `bias` in units of the distance to the light (a point is lit
    /// when it is within bias * distance of the stored depth).
    ShadowMaps(const Scene& scene, const std::vector<ObjectGeometry>& geometry,
               const RayTracer& tracer, int resolution, float bias, int threads = 0);
    /// Light i's visibility at p in [0, 1] (filtered); 1 when the light has shadows off.
    float visibility(std::size_t light, const glm::vec3& p) const;
    std::size_t texelCount() const;

private:
    struct Face {
        glm::vec3 origin, axis, right, up; // perspective: eye and frame; orthographic: plane frame
        float scale = 1;                   // perspective: tan(half fov); orthographic: half extent
        bool orthographic = false;
        std::vector<float> depth; // distance along the ray through the texel (inf: nothing)
    };
    struct Map {
        bool enabled = false;
        std::vector<Face> faces;
    };
    float lookup(const Face& f, const glm::vec3& p, float distance) const;

    int resolution_;
    float bias_;
    std::vector<Map> maps_;
};

} // namespace render
