// Single scattering in homogeneous media (Scene::media) along camera rays, emitted as volumetric
// deep samples: one sample per segment of constant density, cut at shadow boundaries and at the
// hard surfaces inside the medium, so that merging and flattening put surfaces at the right depth
// inside the fog. docs/volumes.md describes the methods and measures them.
//
// Light: every point, spot (cone, soft edge, projected texture) and directional light of the
// scene, through the Henyey-Greenstein phase function of the media present, attenuated by the
// media between the scattering point and the light (closed-form chord lengths) and by the scene's
// surfaces (shadow rays: 1 - opacity per surface crossed, as the surface shader does). The
// environment does not light the media (an unshadowed ambient term would light fog inside closed
// rooms; see docs/volumes.md). Overlapping media add their coefficients.
//
// Where a light is seen: a spot's cone (closed form), and the shadow volumes of the scene's
// surfaces (volume_shadows.h: every triangle, sphere and disk's shadow region intersected with
// the ray in closed form, at the ray's time; transmittance 1 - opacity each, as the surface
// shader's shadow rays count them). Objects too large to trace triangle by triangle cast their
// bounding box's shadow, inside which visibility is sampled with shadow rays.
//
// Three methods (VolumeMethod):
// - RayMarch: N uniform steps across each medium interval (split where a surface or a density
//   change cuts a step), the source taken at each step's midpoint with a shadow ray per light,
//   integrated exactly against the extinction over the step.
// - Hybrid (Wyman and Ramsey): per light, from the first shadow-volume boundary along the ray to
//   the last, march as RayMarch does (same step size, a shadow ray per step); before the first
//   and after the last the light is seen, and those stretches are integrated without marching
//   by the quadrature below.
// - Analytic: the shadow volumes give every visibility change; each stretch of constant
//   visibility is integrated by Gauss-Legendre quadrature of the unshadowed in-scattering, in the
//   equiangular variable for point and spot lights (which cancels 1/r^2 exactly), cut where the
//   spot's soft edge begins and where its projected texture varies (bilinear cells whose texels
//   differ), and graded by optical depth. No shadow rays, except inside inexact bounding shadows
//   (coarse samples, then bisection to `boundaryTolerance`).
//
// Segment alpha: the deep format has one alpha for three channel transmittances. A segment's
// alpha is that of its most transparent channel, 1 - exp(-min_c tau_c); its colour is the exact
// per-channel in-scattered radiance. The extinction a channel has beyond the alpha is folded into
// what lies behind on the same ray: every later segment's colour is multiplied by
// exp(-sum of the earlier excesses tau_c - min tau) (<= 1, so nothing can overflow), and
// VolumeSegment::behind gives that factor for the surfaces behind the segment (the renderer
// multiplies their colour values, not their alpha). The ray's flatten is then exactly the
// per-channel integral; a sample merged in later behind chromatic fog sees exp(-min tau), too
// bright in the denser channels by (exp(-min tau) - exp(-tau_c)). Grey media are exact in every
// case. foldChromatic = false keeps each segment's own colour instead.
#pragma once

#include "lights.h"
#include "scene.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace render {

class RayTracer;

enum class VolumeMethod { RayMarch, Hybrid, Analytic };

struct VolumeOptions {
    VolumeMethod method = VolumeMethod::Analytic;
    int steps = 100;      ///< RayMarch, and Hybrid between its shadow boundaries: steps across each
                          ///< medium interval (a run of media along the ray)
    int coarseSteps = 32; ///< Analytic inside inexact (bounding-box) shadows: shadow-ray samples
                          ///< across a medium interval, then bisection
    int quadratureOrder = 4; ///< Gauss-Legendre nodes per smooth piece (4 is at float precision
                             ///< on the measured scene, docs/volumes.md)
    float boundaryTolerance = 1e-4f; ///< Analytic: bisection stops at this fraction of the interval
    bool foldChromatic = true;       ///< fold the extinction beyond alpha into later colours
    /// Meshes with more triangles cast their bounding box's shadow (sampled by shadow rays).
    int maxShadowTriangles = 512;
    /// > 0: segments are also cut at the depths (1 + depthRatio)^k (ray parameter; k integer), so
    /// none spans more than that factor and every ray cuts at the same depths. A deep sample's
    /// light is spread over its depth by the log law (uniform per optical depth); a lit medium
    /// whose light falls off along the ray (1/r^2, a spot's cone) is placed where it is only at
    /// this resolution (docs/defocus.md, "Validation with fog"). 0: off.
    float depthRatio = 0;
};

/// A segment of medium along a ray, as a deep sample (flags 0: log interpolation).
struct VolumeSegment {
    float tFront = 0, tBack = 0; ///< ray parameter (== depth for camera rays)
    float alpha = 0;             ///< 1 - exp(-min_c opticalDepth_c)
    glm::vec3 color{0};          ///< premultiplied: the in-scattered radiance the segment sends
                                 ///< towards the ray's origin, times the folded excess in front
    glm::vec3 opticalDepth{0};   ///< per channel, sigma_t * length
    glm::vec3 transmittance{1};  ///< per channel, exp(-opticalDepth)
    glm::vec3 behind{1};         ///< multiply the colour of what lies behind tBack by this
    std::uint32_t medium = 0;    ///< index into Scene::media (the densest one present)
};

/// Work counters, for benchmarks.
struct VolumeStats {
    std::uint64_t shadowRays = 0;
    std::uint64_t sourceEvaluations = 0; ///< unshadowed in-scattering evaluations (quadrature)
};

class VolumeIntegrator {
public:
    /// `lights` must be built from `scene`; `scene`, `lights` and `tracer` must outlive the
    /// integrator. Builds the shadow volumes from the world geometry (buildWorldGeometry again:
    /// OBJ meshes are read again) and reads spot textures again for their geometry (the cells
    /// where the projected image varies). Throws deep::Error for a bad medium or options.
    VolumeIntegrator(const Scene& scene, const LightSet& lights, const RayTracer& tracer,
                     const VolumeOptions& options);
    ~VolumeIntegrator();
    VolumeIntegrator(const VolumeIntegrator&) = delete;
    VolumeIntegrator& operator=(const VolumeIntegrator&) = delete;

    /// True when the scene has no media (integrate() then emits nothing).
    bool empty() const;
    /// Segments of every medium the ray crosses between tNear and tFar, in order, cut at each
    /// depth of `surfaceCuts` (the ray's hard-surface hits, sorted) and where a light's
    /// visibility changes (Hybrid, Analytic), into `out` (cleared first). `time` is the frame time
    /// in [0, 1] for moving shadow casters. Thread-safe (const; scratch is per thread).
    void integrate(const glm::vec3& origin, const glm::vec3& direction, float tNear, float tFar,
                   float time, const std::vector<float>& surfaceCuts,
                   std::vector<VolumeSegment>& out, VolumeStats* stats = nullptr) const;

    const VolumeOptions& options() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace render
