// Single scattering in homogeneous media (Scene::media) along camera rays, emitted as volumetric
// deep samples: one sample per segment of constant density, cut at shadow boundaries and at the
// hard surfaces inside the medium, so that merging and flattening put surfaces at the right depth
// inside the fog.
//
// Three methods (VolumeMethod): brute-force ray marching with N steps and a shadow ray per step;
// the hybrid of Wyman and Ramsey (find where visibility of each light changes along the ray from
// the shadow-casting geometry, march only inside those intervals, integrate the lit and unlit
// intervals in closed form); analytic integration of each lit interval of a homogeneous medium.
#pragma once

#include "lights.h"
#include "scene.h"

#include <glm/glm.hpp>

#include <vector>

namespace render {

class RayTracer;

enum class VolumeMethod { RayMarch, Hybrid, Analytic };

struct VolumeOptions {
    VolumeMethod method = VolumeMethod::Analytic;
    int steps = 100; ///< ray marching: steps across each medium interval
};

/// A segment of medium along a ray, as a deep sample: depth range, alpha (1 - transmittance over
/// the segment, per channel averaged to one alpha... see docs/volumes.md), and the in-scattered
/// radiance premultiplied (the light the segment sends to the camera, attenuated within it).
struct VolumeSegment {
    float tFront = 0, tBack = 0; ///< ray parameter (== depth for camera rays)
    float alpha = 0;
    glm::vec3 color{0};
    std::uint32_t medium = 0; ///< index into Scene::media
};

class VolumeIntegrator {
public:
    VolumeIntegrator(const Scene& scene, const LightSet& lights, const RayTracer& tracer, const VolumeOptions& options);
    bool empty() const;
    /// Segments of every medium the ray crosses between tNear and tFar, in order, cut at each
    /// depth of `surfaceCuts` (the ray's hard-surface hits, sorted) and where a light's
    /// visibility changes. `time` is the frame time for moving shadow casters.
    void integrate(const glm::vec3& origin, const glm::vec3& direction, float tNear, float tFar, float time,
                   const std::vector<float>& surfaceCuts, std::vector<VolumeSegment>& out) const;
};

} // namespace render
