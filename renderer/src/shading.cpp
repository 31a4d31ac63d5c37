#include "shading.h"

#include "brdf.h"
#include "ray_tracer.h"
#include "sample_pattern.h"
#include "shadow_map.h"

#include <deep/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace render {

AovSet parseAovs(const std::string& list) {
    AovSet a;
    std::stringstream s(list);
    std::string item;
    while (std::getline(s, item, ',')) {
        if (item == "id")
            a.id = true;
        else if (item == "N")
            a.normal = true;
        else if (item == "P")
            a.position = true;
        else if (item == "diffuse")
            a.diffuse = true;
        else if (item == "specular")
            a.specular = true;
        else if (item == "emission")
            a.emission = true;
        else if (item == "albedo")
            a.albedo = true;
        else if (item == "ao")
            a.ao = true;
        else if (item == "volume")
            a.volume = true;
        else if (item == "indirect")
            a.indirect = true;
        else if (!item.empty())
            throw deep::Error("unknown AOV \"" + item +
                              "\" (expected id, N, P, diffuse, specular, emission, albedo, ao, "
                              "volume or indirect)");
    }
    return a;
}

namespace {

// The value order of a hit: R, G, B, then each requested AOV's components.
std::vector<std::string> valueNames(const AovSet& a) {
    std::vector<std::string> v = {"R", "G", "B"};
    auto add3 = [&](bool on, const std::string& base, const char* x, const char* y, const char* z) {
        if (on) v.insert(v.end(), {base + x, base + y, base + z});
    };
    add3(a.normal, "N", ".x", ".y", ".z");
    add3(a.position, "P", ".x", ".y", ".z");
    add3(a.diffuse, "diffuse", ".R", ".G", ".B");
    add3(a.specular, "specular", ".R", ".G", ".B");
    add3(a.emission, "emission", ".R", ".G", ".B");
    add3(a.albedo, "albedo", ".R", ".G", ".B");
    if (a.ao) v.push_back("ao");
    add3(a.volume, "volume", ".R", ".G", ".B");
    add3(a.indirect, "indirect", ".R", ".G", ".B");
    return v;
}

constexpr float kPi = 3.14159265358979f;

// The BRDF parameters of a material, its own roughness.
SurfaceParameters surfaceOf(const Material& m) {
    SurfaceParameters s;
    s.baseColor = glm::vec3(m.color);
    s.metallic = float(m.metallic);
    s.roughness = float(m.roughness);
    s.specular = float(m.specular);
    s.energyCompensation = m.energyCompensation;
    return s;
}

} // namespace

OutputLayout makeOutputLayout(const AovSet& aovs, bool halfColor) {
    OutputLayout l;
    const deep::ChannelType colorType =
        halfColor ? deep::ChannelType::Half : deep::ChannelType::Float;
    const std::vector<std::string> values = valueNames(aovs);
    std::vector<std::string> names = values;
    names.push_back("A");
    if (aovs.id) names.push_back("id");
    std::sort(names.begin(), names.end()); // OpenEXR's channel order
    for (const std::string& n : names) {
        const bool beauty = n == "R" || n == "G" || n == "B" || n == "A";
        l.channels.push_back({n, n == "id" ? deep::ChannelType::Uint
                                 : beauty  ? colorType
                                           : deep::ChannelType::Float});
    }
    deep::assignRoles(l.channels);
    for (const std::string& n : values)
        l.sampleLayout.valueChannels.push_back(deep::findChannel(l.channels, n));
    l.sampleLayout.alphaChannel = deep::findChannel(l.channels, "A");
    l.sampleLayout.idChannel = aovs.id ? deep::findChannel(l.channels, "id") : -1;
    l.valueCount = int(values.size());
    return l;
}

Shader::Shader(const Scene& scene, const AovSet& aovs, const RayTracer* tracer,
               const ShadingOptions& options, const ShadowMaps* shadowMaps)
    : scene_(scene), aovs_(aovs), tracer_(tracer), options_(options), shadowMaps_(shadowMaps),
      lights_(scene) {
    if (aovs.specular) {
        const std::vector<std::string> names = valueNames(aovs);
        specularValue_ = int(std::find(names.begin(), names.end(), "specular.R") - names.begin());
    }
    aoOn_ = scene.ambientOcclusion.enabled && options.ao != AoMethod::Off && aoSeen(scene, aovs);
    for (const Object& o : scene.objects)
        translucentOccluders_ = translucentOccluders_ || o.material.opacity < 1.0;
    environmentDiffuse_ = options.environmentDiffuse;
    if (environmentDiffuse_ == EnvironmentDiffuseMethod::Scene)
        environmentDiffuse_ = scene.environment.shDiffuse ? EnvironmentDiffuseMethod::Sh
                                                          : EnvironmentDiffuseMethod::Map;
    if (environmentDiffuse_ == EnvironmentDiffuseMethod::Sh) lights_.projectEnvironmentToSh();
    indirect_ = tracer ? resolvedIndirect(scene, options) : IndirectMethod::Off;
    vplClamp_ = options.vplClamp >= 0 ? options.vplClamp : float(scene.indirect.clampDistance);
    if (indirect_ == IndirectMethod::Vpl) {
        IndirectLight settings = scene.indirect;
        if (options.vplPaths > 0) settings.vplPaths = options.vplPaths;
        vpls_ = traceVpls(scene, lights_, *tracer, settings, options.seed);
        if (options.vplShadows == ShadowMethod::Map) {
            // Each VPL as a shadowed point light of its own cube map (bounds matter only to
            // directional lights, so no geometry is needed).
            Scene asLights;
            asLights.camera = scene.camera;
            for (const Vpl& v : vpls_) {
                Light l;
                l.position = glm::dvec3(v.position);
                asLights.lights.push_back(l);
            }
            vplMaps_ = std::make_shared<const ShadowMaps>(asLights, std::vector<ObjectGeometry>{},
                                                          *tracer, options.vplShadowMapResolution,
                                                          options.vplShadowBias);
        }
    }
}

IndirectMethod resolvedIndirect(const Scene& scene, const ShadingOptions& options) {
    if (scene.lights.empty()) return IndirectMethod::Off;
    if (options.indirect == IndirectMethod::Scene)
        return scene.indirect.enabled ? IndirectMethod::Vpl : IndirectMethod::Off;
    return options.indirect;
}

bool aoSeen(const Scene& scene, const AovSet& aovs) {
    return aovs.ao || !scene.lit() || scene.environment.enabled();
}

bool shadingNeedsTracer(const Scene& scene, const ShadingOptions& options) {
    if (scene.ambientOcclusion.enabled && options.ao == AoMethod::Ray) return true;
    if (resolvedIndirect(scene, options) != IndirectMethod::Off) return true;
    if (options.shadows == ShadowMethod::Map)
        return false; // the maps are built with their own tracer
    for (const Light& l : scene.lights)
        if (l.shadows) return true;
    return false;
}

namespace {

// An orthonormal frame around n (Duff et al.'s branchless construction).
void frame(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z), c = n.x * n.y * a;
    t = glm::vec3(1 + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = glm::vec3(c, sign + n.y * n.y * a, -n.y);
}

float rayOffset(const glm::vec3& p) {
    return 1e-4f * std::max(1.0f, std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
}

} // namespace

float Shader::transmittance(const glm::vec3& p, const glm::vec3& n, const glm::vec3& toLight,
                            float distance, float time) const {
    if (!tracer_) return 1.0f;
    thread_local std::vector<SurfaceHit> hits;
    const float eps = rayOffset(p);
    const glm::vec3 origin = p + n * eps;
    const float far = std::isfinite(distance) ? distance * (1 - 1e-4f) - eps : 1e30f;
    if (far <= eps) return 1.0f;
    if (!translucentOccluders_) {
        SurfaceHit h;
        return tracer_->nearestHit(origin, toLight, eps, far, time, h) ? 0.0f : 1.0f;
    }
    tracer_->allHits(origin, toLight, eps, far, time, 64, hits);
    float t = 1.0f;
    for (const SurfaceHit& h : hits) {
        t *= 1.0f - float(scene_.objects[std::size_t(h.object)].material.opacity);
        if (t <= 0.0f) return 0.0f;
    }
    return t;
}

float Shader::rayTracedAo(const glm::vec3& p, const glm::vec3& n, float time,
                          std::uint32_t seed) const {
    if (!aoOn_ || !tracer_ || options_.ao != AoMethod::Ray) return 1.0f;
    glm::vec3 t, b;
    frame(n, t, b);
    const float eps = rayOffset(p);
    const glm::vec3 origin = p + n * eps;
    const int count = std::max(1, options_.aoSamples); // resolved by the renderer when 0
    // Stratified cosine-weighted directions (a jittered grid mapped through sqrt).
    const int side = std::max(1, int(std::sqrt(float(count))));
    int open = 0, total = 0;
    for (int i = 0; i < count; ++i) {
        const int sx = i % side, sy = (i / side) % side;
        const float u1 =
            (float(sx) + unitFloat(hash4(seed, std::uint32_t(i), 11u, 0u))) / float(side);
        const float u2 =
            (float(sy) + unitFloat(hash4(seed, std::uint32_t(i), 12u, 0u))) / float(side);
        const float r = std::sqrt(u1), phi = 2 * kPi * u2;
        const glm::vec3 d = t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
                            n * std::sqrt(std::max(0.0f, 1 - u1));
        SurfaceHit h;
        ++total;
        if (!tracer_->nearestHit(origin, d, eps, float(scene_.ambientOcclusion.radius), time, h))
            ++open;
    }
    return float(open) / float(total);
}

float Shader::lightVisibility(std::size_t light, const LightSample& ls, const glm::vec3& p,
                              const glm::vec3& n, float time) const {
    if (!ls.shadows) return 1.0f;
    if (shadowMaps_) return shadowMaps_->visibility(light, p);
    return transmittance(p, n, ls.toLight, ls.distance, time);
}

glm::vec3 Shader::directIrradiance(const glm::vec3& p, const glm::vec3& n, float time) const {
    glm::vec3 e(0);
    LightSample ls;
    for (std::size_t i = 0; i < lights_.size(); ++i) {
        if (!lights_.sample(i, p, ls)) continue;
        const float cosine = glm::dot(n, ls.toLight);
        if (cosine <= 0) continue;
        e += ls.radiance * (cosine * lightVisibility(i, ls, p, n, time));
    }
    return e;
}

namespace {

// Direction i of `count` stratified cosine-weighted ones around n (a jittered grid through sqrt).
glm::vec3 stratifiedCosine(const glm::vec3& n, const glm::vec3& t, const glm::vec3& b, int i,
                           int count, std::uint32_t seed, std::uint32_t stream) {
    const int side = std::max(1, int(std::sqrt(float(count))));
    const int sx = i % side, sy = (i / side) % side;
    const float u1 =
        (float(sx) + unitFloat(hash4(seed, std::uint32_t(i), stream, 0u))) / float(side);
    const float u2 =
        (float(sy) + unitFloat(hash4(seed, std::uint32_t(i), stream + 1, 0u))) / float(side);
    const float r = std::sqrt(u1), phi = 2 * kPi * u2;
    return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
           n * std::sqrt(std::max(0.0f, 1 - u1));
}

} // namespace

glm::vec3 Shader::tracedBounce(const SurfaceParameters& s, const ShadingPoint& p,
                               const glm::vec3& n, const glm::vec3& v, int count,
                               float clamp) const {
    // Cosine-weighted rays; the surface hit reflects its direct light (Lambert, the albedo a VPL
    // carries); f * L * cos / pdf = f * L * pi. With a clamp distance c only hits nearer than c
    // count, weighted by 1 - t^2 / c^2: what the clamp takes from VPLs there.
    glm::vec3 t, b;
    frame(n, t, b);
    const float eps = rayOffset(p.position);
    const glm::vec3 origin = p.position + n * eps;
    const float reach = clamp > 0 ? clamp : 1e30f;
    glm::vec3 sum(0);
    for (int i = 0; i < count; ++i) {
        const glm::vec3 d = stratifiedCosine(n, t, b, i, count, p.seed, clamp > 0 ? 41u : 21u);
        SurfaceHit h;
        if (!tracer_->nearestHit(origin, d, eps, reach, p.time, h)) continue;
        const Object& o = scene_.objects[std::size_t(h.object)];
        if (o.matte) continue;
        const glm::vec3 albedo =
            glm::vec3(o.material.color) * float((1 - o.material.metallic) * o.material.opacity);
        if (albedo == glm::vec3(0)) continue;
        const glm::vec3 y = origin + d * h.t;
        const glm::vec3 ny = glm::dot(h.normal, d) > 0 ? -h.normal : h.normal;
        const glm::vec3 radiance = albedo * directIrradiance(y, ny, p.time) / kPi;
        const float w = clamp > 0 ? std::max(0.0f, 1 - h.t * h.t / (clamp * clamp)) : 1.0f;
        sum += evaluateLobes(s, n, d, v).diffuse * radiance * (kPi * w);
    }
    return sum / float(count);
}

glm::vec3 Shader::indirectLight(const SurfaceParameters& s, const ShadingPoint& p,
                                const glm::vec3& n, const glm::vec3& v) const {
    if (indirect_ == IndirectMethod::PathTraced)
        return tracedBounce(s, p, n, v, std::max(1, options_.indirectSamples), 0);
    glm::vec3 sum(0);
    if (indirect_ != IndirectMethod::Vpl) return sum;
    for (std::size_t i = 0; i < vpls_.size(); ++i) {
        glm::vec3 l;
        float distance = 0;
        const glm::vec3 e = vplIrradiance(vpls_[i], p.position, n, vplClamp_, l, distance);
        if (e == glm::vec3(0)) continue;
        const float shadow = vplMaps_ ? vplMaps_->visibility(i, p.position)
                                      : transmittance(p.position, n, l, distance, p.time);
        if (shadow <= 0) continue;
        sum += evaluateLobes(s, n, l, v).diffuse * e * shadow;
    }
    if (options_.vplCompensationRays > 0 && vplClamp_ > 0)
        sum += tracedBounce(s, p, n, v, options_.vplCompensationRays, vplClamp_);
    return sum;
}

glm::vec3 Shader::environmentDiffuse(const ShadingPoint& p, const glm::vec3& n) const {
    if (environmentDiffuse_ == EnvironmentDiffuseMethod::Sh) return lights_.environmentDiffuseSh(n);
    if (environmentDiffuse_ != EnvironmentDiffuseMethod::Ray) return lights_.environmentDiffuse(n);
    // Cosine-weighted directions: their mean radiance is (1/pi) * the cosine-weighted integral.
    glm::vec3 t, b;
    frame(n, t, b);
    const int count = std::max(1, options_.environmentRays);
    glm::vec3 sum(0);
    for (int i = 0; i < count; ++i)
        sum += lights_.environmentRadiance(stratifiedCosine(n, t, b, i, count, p.seed, 31u));
    return sum / float(count);
}

NormalFootprint Shader::relativeFootprint(const ShadingPoint& p, const glm::vec3& n,
                                          std::size_t light, const LightSample& ls) const {
    // The half vector at the footprint's ends (light and view seen from there), so the spans
    // are those of n - h, the lobe's argument, not of n alone.
    auto halfAt = [&](const glm::vec3& d) {
        LightSample there;
        const glm::vec3 l =
            lights_.sample(light, p.position + d, there) ? there.toLight : ls.toLight;
        const glm::vec3 v =
            p.cameraDistance > 0 ? glm::normalize(p.toCamera * p.cameraDistance - d) : p.toCamera;
        return glm::normalize(l + v);
    };
    const float side = glm::dot(n, p.normal) < 0 ? -1.0f : 1.0f; // two-sided: n flipped
    NormalFootprint f;
    f.spanU = side * p.footprint.spanU -
              (halfAt(0.5f * p.footprintPositionU) - halfAt(-0.5f * p.footprintPositionU));
    f.spanV = side * p.footprint.spanV -
              (halfAt(0.5f * p.footprintPositionV) - halfAt(-0.5f * p.footprintPositionV));
    return f;
}

float Shader::shade(const ShadingPoint& p, float* values) const {
    const Object& o = scene_.objects[std::size_t(p.object)];
    const Material& m = o.material;
    const float alpha = float(m.opacity);
    glm::vec3 n = p.normal;
    if (glm::dot(n, p.toCamera) < 0) n = -n; // two-sided

    // A matte's values are premultiplied by 0 below: its light is never seen, so none of it
    // (AO, shadow rays, environment, bounces) is computed.
    const bool seen = !o.matte;
    float ao = 1.0f;
    if (aoOn_ && seen) ao = p.ao >= 0 ? p.ao : rayTracedAo(p.position, n, p.time, p.seed);

    glm::vec3 diffuse(0), specular(0), indirect(0);
    const glm::vec3 emission = glm::vec3(m.emission);
    const glm::vec3 base = glm::vec3(m.color);
    if (!seen) {
    } else if (!scene_.lit()) {
        const float facing = std::abs(glm::dot(n, p.toCamera));
        diffuse = base * (0.25f * ao + 0.75f * facing);
    } else {
        SurfaceParameters s = surfaceOf(m);
        s.roughness = widenedRoughness(float(m.roughness), p.normalVariance);
        const glm::vec3& v = p.toCamera;
        // A footprint filters the lights' lobe itself: the unwidened roughness there.
        const bool filtered = !p.footprint.empty();
        const SurfaceParameters sharp = surfaceOf(m);
        LightSample ls;
        float* deferred = seen ? p.deferredVisibility : nullptr;
        if (deferred) std::fill(deferred, deferred + lights_.size(), 0.0f);
        for (std::size_t i = 0; i < lights_.size(); ++i) {
            if (!lights_.sample(i, p.position, ls)) continue;
            const float cosine = glm::dot(n, ls.toLight);
            if (cosine <= 0) continue;
            const float shadow = lightVisibility(i, ls, p.position, n, p.time);
            if (shadow <= 0) continue;
            const BrdfLobes f =
                evaluateLobes(filtered || deferred ? sharp : s, n, ls.toLight, v,
                              filtered ? relativeFootprint(p, n, i, ls) : p.footprint);
            const glm::vec3 e = ls.radiance * (cosine * shadow);
            diffuse += f.diffuse * e;
            if (deferred)
                deferred[i] = shadow;
            else
                specular += f.specular * e;
        }
        if (lights_.hasEnvironment()) {
            const float nv = std::max(0.0f, glm::dot(n, v));
            const BrdfLobes env = environmentReflectance(s, nv);
            const glm::vec3 r = 2.0f * nv * n - v;
            diffuse += ao * env.diffuse * environmentDiffuse(p, n);
            specular += ao * env.specular * lights_.environmentSpecular(r, s.roughness);
        }
        if (indirect_ != IndirectMethod::Off) {
            indirect = indirectLight(s, p, n, v);
            diffuse += indirect;
        }
    }
    const float w = o.matte ? 0.0f : alpha; // premultiplication; mattes emit nothing
    const glm::vec3 beauty = emission + diffuse + specular;
    int k = 0;
    auto put3 = [&](const glm::vec3& c) {
        values[k++] = c.x * w, values[k++] = c.y * w, values[k++] = c.z * w;
    };
    put3(beauty);
    if (aovs_.normal) put3(n);
    if (aovs_.position) put3(p.position);
    if (aovs_.diffuse) put3(diffuse);
    if (aovs_.specular) put3(specular);
    if (aovs_.emission) put3(emission);
    if (aovs_.albedo) put3(base);
    if (aovs_.ao) values[k++] = ao * w;
    if (aovs_.volume) put3(glm::vec3(0));
    if (aovs_.indirect) put3(indirect);
    return alpha;
}

void Shader::addLightSpecular(const ShadingPoint& p, const float* visibility, float* values) const {
    const Object& o = scene_.objects[std::size_t(p.object)];
    if (o.matte || lights_.size() == 0) return;
    const Material& m = o.material;
    glm::vec3 n = p.normal;
    if (glm::dot(n, p.toCamera) < 0) n = -n; // two-sided, as shade()
    const SurfaceParameters s = surfaceOf(m);
    glm::vec3 specular(0);
    LightSample ls;
    for (std::size_t i = 0; i < lights_.size(); ++i) {
        if (visibility[i] <= 0 || !lights_.sample(i, p.position, ls)) continue;
        const float cosine = glm::dot(n, ls.toLight);
        if (cosine <= 0) continue;
        specular += evaluateLobes(s, n, ls.toLight, p.toCamera).specular * ls.radiance *
                    (cosine * visibility[i]);
    }
    const glm::vec3 c = specular * float(m.opacity);
    values[0] += c.x, values[1] += c.y, values[2] += c.z;
    if (specularValue_ >= 0) {
        float* v = values + specularValue_;
        v[0] += c.x, v[1] += c.y, v[2] += c.z;
    }
}

} // namespace render
