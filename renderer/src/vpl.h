// Instant radiosity (Keller 1997): paths traced from the point and spot lights leave virtual
// point lights (VPLs) where they meet diffuse surfaces; a VPL sends its power out as a Lambert
// emitter, so shading with every VPL gives the light that bounced off the scene. The set depends
// only on the scene and the seed (traced once a frame, on one thread, at frame time 0), so every
// tile of a farm job sees the same VPLs. A directional light's paths start on the disk of the
// scene's bounding sphere perpendicular to it.
#pragma once

#include "lights.h"
#include "scene.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace render {

class RayTracer;

struct Vpl {
    glm::vec3 position; ///< on the surface, nudged off it along the normal
    glm::vec3 normal;   ///< unit, on the side the light came from
    glm::vec3 power;    ///< flux it re-emits (W), Lambertian about the normal
};

/// `indirect.vplPaths` paths from every light: from a point or spot light directions stratified
/// over its emission solid angle, from a directional light parallel rays stratified over the disk
/// of the scene's bounding sphere perpendicular to it (each carrying the irradiance times the
/// disk's area over the paths). Each path leaves a VPL at up to `indirect.bounces` surfaces
/// (cosine-weighted continuation, power times the diffuse albedo, (1 - metallic) * colour *
/// opacity). Matte objects and metals absorb.
std::vector<Vpl> traceVpls(const Scene& scene, const LightSet& lights, const RayTracer& tracer,
                           const IndirectLight& indirect, std::uint32_t seed);

/// Irradiance at x (unit normal n) from one VPL, unshadowed: power / pi * cos_vpl * cos_x /
/// max(d^2, clamp^2), zero behind either surface. `toVpl` and `distance` receive the direction
/// and distance to it.
glm::vec3 vplIrradiance(const Vpl& vpl, const glm::vec3& x, const glm::vec3& n, float clamp,
                        glm::vec3& toVpl, float& distance);

} // namespace render
