// What a surface point sends to the camera, in the channel layout of the deep output.
//
// Lit scenes (lights or an environment): emission, plus every light through the metallic/
// roughness BRDF (brdf.h) with ray-traced shadows (the transmittance of the surfaces between the
// point and the light: 1 - opacity each), plus the environment through the same BRDF's split-sum
// reflectance, unshadowed but multiplied by ambient occlusion when it is on; its diffuse part
// from the cosine-convolved map, the spherical-harmonic projection (sh_lighting.h) or cosine-
// weighted rays. Light bounced off other surfaces, when asked for (the scene's "indirect" or the
// options), through the diffuse lobe: from virtual point lights (vpl.h) seen by shadow rays or a
// cube shadow map a VPL, or path traced (one bounce, the reference). Scenes without lights get a
// headlight: emission + colour * (0.25 ao + 0.75 |N.V|). Surfaces are two-sided.
// Matte objects emit nothing and hold out (flag 0x02).
#pragma once

#include "brdf.h"
#include "lights.h"
#include "scene.h"
#include "vpl.h"

#include <deep/channel.h>
#include <deep/sample_accumulator.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace render {

class RayTracer;
struct SurfaceParameters;

/// Optional per-sample channels beyond R, G, B, A. Colour AOVs are premultiplied like R, G, B.
struct AovSet {
    bool id = false;       ///< "id" (UINT): the object's id
    bool normal = false;   ///< "N.x", "N.y", "N.z": world normal (facing the camera)
    bool position = false; ///< "P.x", "P.y", "P.z": world position
    bool diffuse =
        false; ///< "diffuse.R/G/B": light through the diffuse lobe (direct + environment)
    bool specular = false; ///< "specular.R/G/B"
    bool emission = false; ///< "emission.R/G/B"
    bool albedo = false;   ///< "albedo.R/G/B": the base colour
    bool ao = false;       ///< "ao": ambient occlusion (1 = open), on hard-surface samples
    bool volume = false;   ///< "volume.R/G/B": light in-scattered by media (volume samples only)
    bool indirect = false; ///< "indirect.R/G/B": light bounced off other surfaces (VPLs or traced)
};

/// Parses a comma-separated list of id, N, P, diffuse, specular, emission, albedo, ao, volume,
/// indirect.
AovSet parseAovs(const std::string& list);

/// The deep output's channels and where each hit value goes.
struct OutputLayout {
    std::vector<deep::Channel> channels;
    deep::SampleLayout sampleLayout;
    int valueCount = 0; ///< values per hit: R, G, B, then the AOVs in the order of AovSet
};

OutputLayout makeOutputLayout(const AovSet& aovs, bool halfColor);

enum class AoMethod { Off, Ray, Hbao };
enum class ShadowMethod { Ray, Map };
/// Bounced light: Scene = VPLs when the scene's "indirect" is enabled, else none.
enum class IndirectMethod { Scene, Off, Vpl, PathTraced };
/// The environment's diffuse term: Scene = Sh when the scene's environment says "sh", else Map.
enum class EnvironmentDiffuseMethod { Scene, Map, Sh, Ray };

class ShadowMaps;

struct ShadingOptions {
    AoMethod ao = AoMethod::Ray; ///< used when the scene enables ambient occlusion
    /// Ray-traced AO: cosine-weighted rays a shading point. 0 = automatic: enough for 64 a
    /// pixel (64 / camera samples in ray mode, where every camera sample is shaded; 32 for
    /// micropolygons, shaded about once a pixel).
    int aoSamples = 0;
    ShadowMethod shadows = ShadowMethod::Ray; ///< shadow rays, or shadow maps (shadow_map.h)
    int shadowMapResolution = 1024;           ///< texels a side
    float shadowBias = 0.005f; ///< shadow maps: in units of the distance to the light
    IndirectMethod indirect = IndirectMethod::Scene;
    int vplPaths = 0; ///< paths a light; 0 = the scene's indirect.vpls
    /// VPL visibility: shadow rays, or a small cube shadow map a VPL (shadow_map.h).
    ShadowMethod vplShadows = ShadowMethod::Ray;
    int vplShadowMapResolution = 64; ///< texels a cube-face side
    float vplShadowBias = 0.05f;     ///< larger than the lights': VPLs see their neighbours grazing
    float vplClamp = -1;             ///< VPL clamp distance; < 0 = the scene's indirect.clamp
    /// Rays a shading point that return the first bounce's light the clamp removes (hits nearer
    /// than the clamp distance, path traced); 0 = none.
    int vplCompensationRays = 0;
    int indirectSamples = 256; ///< PathTraced: cosine-weighted rays a shading point
    EnvironmentDiffuseMethod environmentDiffuse = EnvironmentDiffuseMethod::Scene;
    int environmentRays = 256; ///< Ray environment term: cosine-weighted directions a point
    std::uint32_t seed = 0;    ///< of the VPL paths (the render's seed)
};

/// How the lights' specular lobe is shaded on micropolygons. Widen: at the vertices, each
/// vertex's lobe widened by specularWidening times the largest squared angle to its grid
/// neighbours' normals (ShadingPoint::normalVariance), so a highlight narrower than a
/// micropolygon is not missed or caught by the vertices. Footprint: at the vertices, averaged
/// over the normals from half-way to the vertex's neighbours on each grid axis
/// (ShadingPoint::footprint), which the vertices' interpolation integrates at any rate.
/// PerSample: at every camera sample that hits a micropolygon, with the position and normal
/// interpolated there and the lights' visibility interpolated from the vertices, so highlights
/// are sampled as in ray mode and converge with it as the rate falls. In the last two,
/// specularWidening widens the environment's lobe only.
enum class SpecularFilter { Widen, Footprint, PerSample };

struct ShadingPoint {
    glm::vec3 position;
    glm::vec3 normal;   ///< unit; flipped to face the camera when needed
    glm::vec3 toCamera; ///< unit, from the point towards the eye
    int object;
    float time = 0;         ///< frame time (shadow and AO rays see moving objects there)
    std::uint32_t seed = 0; ///< decorrelates the point's AO rays from its neighbours'
    float ao = -1;          ///< precomputed AO (HBAO) in [0, 1]; < 0: compute it here if needed
    /// Squared angle (radians^2) of the normals the point stands for (a micropolygon vertex:
    /// towards its grid neighbours): widens the specular lobe (brdf.h widenedRoughness).
    float normalVariance = 0;
    /// The normals the point stands for (a micropolygon vertex: half-way to its grid
    /// neighbours): non-empty, the light sources' specular lobe is averaged over them
    /// (brdf.h ggxDFootprint) and normalVariance widens the environment's only.
    NormalFootprint footprint{};
    /// The positions across the footprint (world, from the first to the last of each span's
    /// ends) and the distance to the eye: the half vector's change across it counts too.
    glm::vec3 footprintPositionU{0}, footprintPositionV{0};
    float cameraDistance = 0;
    /// Non-null: the lights' specular is left out of shade() and each light's visibility (0
    /// where it does not reach the point) is written here, lights().size() floats, for
    /// addLightSpecular at the camera samples (micropolygon vertices, per-sample highlights).
    float* deferredVisibility = nullptr;
};

/// The indirect method `options` resolve to for `scene` (never Scene).
IndirectMethod resolvedIndirect(const Scene& scene, const ShadingOptions& options);

/// True when ambient occlusion can change what is written: the ao AOV, the headlight model of an
/// unlit scene, or an environment term (AO multiplies nothing else, so lights alone skip it).
bool aoSeen(const Scene& scene, const AovSet& aovs);

/// True when shading `scene` with `options` traces rays (ray-traced AO, shadow rays, indirect).
bool shadingNeedsTracer(const Scene& scene, const ShadingOptions& options);

class Shader {
public:
    /// `tracer` answers shadow and AO rays; null renders without them (no shadows, AO = 1).
    /// `shadowMaps`, when given, answers the lights' visibility instead of shadow rays.
    Shader(const Scene& scene, const AovSet& aovs, const RayTracer* tracer = nullptr,
           const ShadingOptions& options = {}, const ShadowMaps* shadowMaps = nullptr);
    /// Writes valueCount premultiplied values into `values` and returns the alpha.
    float shade(const ShadingPoint& p, float* values) const;
    /// Adds the lights' specular at p (a camera sample on a micropolygon: its position, normal
    /// and view) to `values` (the beauty and the specular AOV), each light weighted by
    /// `visibility` (interpolated from the vertices' deferredVisibility). The lobe is the
    /// material's own, unwidened: the camera samples integrate it as in ray mode.
    void addLightSpecular(const ShadingPoint& p, const float* visibility, float* values) const;
    /// Ambient occlusion at p by ray tracing (1 when AO is off or there is no tracer).
    float rayTracedAo(const glm::vec3& p, const glm::vec3& n, float time, std::uint32_t seed) const;
    bool needsAo() const { return aoOn_; }
    /// The lights (textures and environment read once); volume integration shares them.
    const LightSet& lights() const { return lights_; }
    /// The virtual point lights (empty unless the indirect method is Vpl).
    const std::vector<Vpl>& vpls() const { return vpls_; }
    IndirectMethod indirectMethod() const { return indirect_; }
    EnvironmentDiffuseMethod environmentDiffuseMethod() const { return environmentDiffuse_; }

private:
    NormalFootprint relativeFootprint(const ShadingPoint& p, const glm::vec3& n, std::size_t light,
                                      const LightSample& ls) const;
    float transmittance(const glm::vec3& p, const glm::vec3& n, const glm::vec3& toLight,
                        float distance, float time) const;
    float lightVisibility(std::size_t light, const LightSample& ls, const glm::vec3& p,
                          const glm::vec3& n, float time) const;
    /// Irradiance at p (normal n) straight from the lights, shadowed.
    glm::vec3 directIrradiance(const glm::vec3& p, const glm::vec3& n, float time) const;
    /// One bounce path traced with `count` rays; with clamp > 0 only the part VPLs clamped at
    /// that distance miss.
    glm::vec3 tracedBounce(const SurfaceParameters& s, const ShadingPoint& p, const glm::vec3& n,
                           const glm::vec3& v, int count, float clamp) const;
    /// Light bounced off other surfaces leaving p towards v through the diffuse lobe.
    glm::vec3 indirectLight(const SurfaceParameters& s, const ShadingPoint& p, const glm::vec3& n,
                            const glm::vec3& v) const;
    glm::vec3 environmentDiffuse(const ShadingPoint& p, const glm::vec3& n) const;

    const Scene& scene_;
    AovSet aovs_;
    const RayTracer* tracer_;
    ShadingOptions options_;
    const ShadowMaps* shadowMaps_;
    LightSet lights_;
    bool aoOn_ = false;
    bool translucentOccluders_ = false; // else shadow rays stop at the first hit
    IndirectMethod indirect_ = IndirectMethod::Off;
    EnvironmentDiffuseMethod environmentDiffuse_ = EnvironmentDiffuseMethod::Map;
    float vplClamp_ = 0;
    int specularValue_ = -1; // where "specular.R" is among a hit's values; -1: no such AOV
    std::vector<Vpl> vpls_;
    std::shared_ptr<const ShadowMaps> vplMaps_; // with vplShadows == Map
};

} // namespace render
