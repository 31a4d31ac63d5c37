#include "shadow_map.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

namespace render {
namespace {

struct Bounds {
    glm::vec3 lo{HUGE_VALF}, hi{-HUGE_VALF};
    void add(const glm::vec3& p) { lo = glm::min(lo, p), hi = glm::max(hi, p); }
};

Bounds sceneBounds(const std::vector<ObjectGeometry>& geometry) {
    Bounds b;
    for (const ObjectGeometry& g : geometry)
        for (int t = 0; t < 2; ++t) {
            if (g.kind == ShapeKind::Sphere || g.kind == ShapeKind::Disk) {
                b.add(g.centre[t] - glm::vec3(g.radius[t])),
                    b.add(g.centre[t] + glm::vec3(g.radius[t]));
            } else {
                for (const glm::vec3& p : g.mesh.positions[t]) b.add(p);
            }
        }
    return b;
}

void frameAround(const glm::vec3& axis, glm::vec3& right, glm::vec3& up) {
    const glm::vec3 helper = std::abs(axis.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    right = glm::normalize(glm::cross(axis, helper));
    up = glm::cross(right, axis);
}

} // namespace

ShadowMaps::ShadowMaps(const Scene& scene, const std::vector<ObjectGeometry>& geometry,
                       const RayTracer& tracer, int resolution, float bias, int threads)
    : resolution_(std::max(2, resolution)), bias_(bias) {
    const Bounds bounds = sceneBounds(geometry);
    const glm::vec3 centre = 0.5f * (bounds.lo + bounds.hi);
    const float extent = 0.5f * glm::length(bounds.hi - bounds.lo) + 1e-3f;
    const float time = float(scene.camera.shutterOpen);
    for (const Light& l : scene.lights) {
        Map m;
        m.enabled = l.shadows;
        if (!l.shadows) {
            maps_.push_back(std::move(m));
            continue;
        }
        const glm::vec3 pos(l.position), dir = glm::normalize(glm::vec3(l.direction));
        if (l.kind == LightKind::Spot) {
            Face f;
            f.origin = pos, f.axis = dir,
            f.scale = std::tan(glm::radians(float(l.coneAngleDegrees)));
            frameAround(dir, f.right, f.up);
            m.faces.push_back(f);
        } else if (l.kind == LightKind::Point) {
            const glm::vec3 axes[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                       {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
            for (const glm::vec3& a : axes) {
                Face f;
                f.origin = pos, f.axis = a, f.scale = 1.0f; // 90 degree faces
                frameAround(a, f.right, f.up);
                m.faces.push_back(f);
            }
        } else {
            Face f;
            f.orthographic = true;
            f.axis = dir, f.scale = extent;
            f.origin = centre - dir * (2 * extent); // the plane the rays start from
            frameAround(dir, f.right, f.up);
            m.faces.push_back(f);
        }
        for (Face& f : m.faces) {
            f.depth.assign(std::size_t(resolution_) * std::size_t(resolution_), HUGE_VALF);
            tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
            arena.execute([&] {
                tbb::parallel_for(
                    tbb::blocked_range<int>(0, resolution_),
                    [&](const tbb::blocked_range<int>& rows) {
                        for (int y = rows.begin(); y != rows.end(); ++y)
                            for (int x = 0; x < resolution_; ++x) {
                                const float u = 2 * (x + 0.5f) / resolution_ - 1,
                                            v = 2 * (y + 0.5f) / resolution_ - 1;
                                glm::vec3 o = f.origin, d;
                                if (f.orthographic) {
                                    o += (f.right * u + f.up * v) * f.scale;
                                    d = f.axis;
                                } else {
                                    d = glm::normalize(f.axis + (f.right * u + f.up * v) * f.scale);
                                }
                                SurfaceHit h;
                                if (tracer.nearestHit(o, d, 0.0f, 1e30f, time, h))
                                    f.depth[std::size_t(y) * std::size_t(resolution_) +
                                            std::size_t(x)] = h.t;
                            }
                    });
            });
        }
        maps_.push_back(std::move(m));
    }
}

std::size_t ShadowMaps::texelCount() const {
    std::size_t n = 0;
    for (const Map& m : maps_)
        for (const Face& f : m.faces) n += f.depth.size();
    return n;
}

float ShadowMaps::lookup(const Face& f, const glm::vec3& p, float distance) const {
    float u, v;
    if (f.orthographic) {
        const glm::vec3 d = p - f.origin;
        u = glm::dot(d, f.right) / f.scale, v = glm::dot(d, f.up) / f.scale;
        distance = glm::dot(d, f.axis);
    } else {
        const glm::vec3 d = p - f.origin;
        const float z = glm::dot(d, f.axis);
        if (z <= 0) return 1.0f;
        u = glm::dot(d, f.right) / (z * f.scale), v = glm::dot(d, f.up) / (z * f.scale);
    }
    if (u < -1 || u > 1 || v < -1 || v > 1) return 1.0f;
    // 2x2 percentage-closer filtering: bilinear weights of the four nearest comparisons.
    const float x = (u + 1) * 0.5f * resolution_ - 0.5f, y = (v + 1) * 0.5f * resolution_ - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - x0, fy = y - y0;
    const float tolerance = bias_ * distance;
    auto lit = [&](int xx, int yy) {
        xx = std::clamp(xx, 0, resolution_ - 1), yy = std::clamp(yy, 0, resolution_ - 1);
        return distance <= f.depth[std::size_t(yy) * std::size_t(resolution_) + std::size_t(xx)] +
                               tolerance
                   ? 1.0f
                   : 0.0f;
    };
    return (1 - fy) * ((1 - fx) * lit(x0, y0) + fx * lit(x0 + 1, y0)) +
           fy * ((1 - fx) * lit(x0, y0 + 1) + fx * lit(x0 + 1, y0 + 1));
}

float ShadowMaps::visibility(std::size_t light, const glm::vec3& p) const {
    const Map& m = maps_[light];
    if (!m.enabled || m.faces.empty()) return 1.0f;
    if (m.faces.size() == 1) {
        const Face& f = m.faces[0];
        return lookup(f, p, glm::length(p - f.origin));
    }
    // Cube: the face whose axis is nearest the direction to the point.
    const glm::vec3 d = p - m.faces[0].origin;
    const glm::vec3 a = glm::abs(d);
    const int face = a.x >= a.y && a.x >= a.z ? (d.x > 0 ? 0 : 1)
                     : a.y >= a.z             ? (d.y > 0 ? 2 : 3)
                                              : (d.z > 0 ? 4 : 5);
    return lookup(m.faces[std::size_t(face)], p, glm::length(d));
}

} // namespace render
