#include "vpl.h"

#include "ray_tracer.h"
#include "sample_pattern.h"

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

float offsetFor(const glm::vec3& p) {
    return 1e-4f * std::max(1.0f, std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
}

glm::vec3 cosineDirection(const glm::vec3& n, float u1, float u2) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
    const glm::vec3 t(1 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    const glm::vec3 bt(b, sign + n.y * n.y * a, -n.y);
    const float r = std::sqrt(u1), phi = 2 * kPi * u2;
    return glm::normalize(t * (r * std::cos(phi)) + bt * (r * std::sin(phi)) +
                          n * std::sqrt(std::max(0.0f, 1 - u1)));
}

// Van der Corput's radical inverse of j in base 2, in [0, 1).
float radicalInverse(std::uint32_t j) {
    j = (j << 16) | (j >> 16);
    j = ((j & 0x00ff00ffu) << 8) | ((j & 0xff00ff00u) >> 8);
    j = ((j & 0x0f0f0f0fu) << 4) | ((j & 0xf0f0f0f0u) >> 4);
    j = ((j & 0x33333333u) << 2) | ((j & 0xccccccccu) >> 2);
    j = ((j & 0x55555555u) << 1) | ((j & 0xaaaaaaaau) >> 1);
    return float(j >> 8) * (1.0f / 16777216.0f);
}

} // namespace

std::vector<Vpl> traceVpls(const Scene& scene, const LightSet& lights, const RayTracer& tracer,
                           const IndirectLight& indirect, std::uint32_t seed) {
    std::vector<Vpl> vpls;
    const int paths = std::max(1, indirect.vplPaths);
    // Directional lights' paths start on the disk of the scene's bounding sphere facing them.
    glm::vec3 centre(0);
    float radius = 0;
    const bool bounded = tracer.boundingSphere(centre, radius) && radius > 0;
    for (std::size_t i = 0; i < lights.size(); ++i)
        for (int j = 0; j < paths; ++j) {
            const std::uint32_t li = std::uint32_t(i), pj = std::uint32_t(j);
            // Stratified in cos(theta), jittered in both.
            const float u1 = (float(j) + unitFloat(hash4(seed, li, pj, 101u))) / float(paths);
            const float u2 = unitFloat(hash4(seed, li, pj, 102u));
            // Over a directional light's disk the objects' outlines cut across every ring of u1,
            // so the angle is stratified too: Hammersley's radical inverse, rotated per light.
            const float rotated = radicalInverse(pj) + unitFloat(hash4(seed, li, 0u, 103u));
            glm::vec3 origin, direction;
            float solidAngle = 0, area = 0;
            const bool parallel =
                bounded && lights.emitParallel(i, u1, rotated - std::floor(rotated), centre, radius,
                                               origin, direction, area);
            if (!parallel && !lights.emit(i, u1, u2, origin, direction, solidAngle)) break;
            glm::vec3 flux(0);
            for (int bounce = 0; bounce < indirect.bounces; ++bounce) {
                SurfaceHit h;
                const float eps = bounce == 0 ? 0.0f : offsetFor(origin);
                if (!tracer.nearestHit(origin, direction, eps, 1e30f, 0.0f, h)) break;
                const glm::vec3 x = origin + direction * h.t;
                if (bounce == 0) {
                    // The light's radiant intensity towards x (cone edge, gobo) over the paths;
                    // a directional light's irradiance times the disk's share of each path.
                    LightSample ls;
                    if (!lights.sample(i, x, ls)) break;
                    flux = parallel ? ls.radiance * (area / float(paths))
                                    : ls.radiance * (h.t * h.t) * (solidAngle / float(paths));
                }
                const Object& o = scene.objects[std::size_t(h.object)];
                if (o.matte) break;
                const glm::vec3 albedo = glm::vec3(o.material.color) *
                                         float((1 - o.material.metallic) * o.material.opacity);
                flux *= albedo;
                if (flux == glm::vec3(0)) break;
                const glm::vec3 n = glm::dot(h.normal, direction) > 0 ? -h.normal : h.normal;
                vpls.push_back({x + n * offsetFor(x), n, flux});
                origin = x + n * offsetFor(x);
                const std::uint32_t b = std::uint32_t(bounce);
                direction = cosineDirection(n, unitFloat(hash4(seed, li, pj, 200u + 2 * b)),
                                            unitFloat(hash4(seed, li, pj, 201u + 2 * b)));
            }
        }
    return vpls;
}

glm::vec3 vplIrradiance(const Vpl& vpl, const glm::vec3& x, const glm::vec3& n, float clamp,
                        glm::vec3& toVpl, float& distance) {
    const glm::vec3 d = vpl.position - x;
    const float d2 = glm::dot(d, d);
    if (!(d2 > 0)) return glm::vec3(0);
    distance = std::sqrt(d2);
    toVpl = d / distance;
    const float cosX = glm::dot(n, toVpl), cosV = -glm::dot(vpl.normal, toVpl);
    if (cosX <= 0 || cosV <= 0) return glm::vec3(0);
    return vpl.power * (cosX * cosV / (kPi * std::max(d2, clamp * clamp)));
}

} // namespace render
