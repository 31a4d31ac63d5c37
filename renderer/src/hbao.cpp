#include "hbao.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

template <class Fn>
void forRows(int rows, int threads, Fn&& fn) {
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& r) {
            for (int y = r.begin(); y != r.end(); ++y) fn(y);
        });
    });
}

} // namespace

SubpixelBuffer buildSubpixelBuffer(const RayTracer& tracer, const CameraModel& camera,
                                   const SamplePattern& pattern64, const deep::Box2i& window,
                                   bool halfResolution, int threads) {
    SubpixelBuffer b;
    b.window = window;
    b.perPixel = halfResolution ? 4 : 8;
    const int pw = window.max.x - window.min.x + 1, ph = window.max.y - window.min.y + 1;
    b.width = pw * b.perPixel, b.height = ph * b.perPixel;
    const std::size_t n = std::size_t(b.width) * std::size_t(b.height);
    b.depth.assign(n, HUGE_VALF), b.normal.assign(n, glm::vec3(0)),
        b.position.assign(n, glm::vec3(0)), b.time.assign(n, 0);
    const Camera& cam = camera.camera();
    forRows(b.height, threads, [&](int ty) {
        const int py = window.min.y + ty / b.perPixel;
        const int syDown = ty % b.perPixel; // texel row inside the pixel, from the top
        for (int tx = 0; tx < b.width; ++tx) {
            const int px = window.min.x + tx / b.perPixel, sx = tx % b.perPixel;
            // The 64-sample pattern's ray of this subpixel (at half: of the block's lower-left).
            const int scale = 8 / b.perPixel;
            const int subX = sx * scale,
                      subY = 7 - (syDown * scale + scale - 1); // sy counts from the bottom
            const CameraSample s = pattern64.sample(px, py, subY * 8 + subX);
            const Ray ray = camera.ray(s.x, s.y, s.lensX, s.lensY);
            SurfaceHit h;
            const std::size_t i = b.index(tx, ty);
            b.time[i] = s.time;
            if (!tracer.nearestHit(ray.origin, ray.direction, float(cam.nearDepth),
                                   float(cam.farDepth), s.time, h))
                continue;
            b.depth[i] = h.t;
            b.position[i] = ray.origin + ray.direction * h.t;
            glm::vec3 nrm = h.normal;
            if (glm::dot(nrm, ray.direction) > 0) nrm = -nrm;
            b.normal[i] = nrm;
        }
    });
    return b;
}

std::vector<float> computeHbao(const SubpixelBuffer& b, const CameraModel& camera,
                               const HbaoOptions& o) {
    std::vector<float> ao(b.depth.size(), 1.0f);
    const float texelsPerPixel = float(b.perPixel);
    const float sinBias = std::sin(glm::radians(o.angleBiasDegrees));
    const int dirs = std::max(1, o.directions), steps = std::max(1, o.steps);
    forRows(b.height, o.threads, [&](int ty) {
        for (int tx = 0; tx < b.width; ++tx) {
            const std::size_t i = b.index(tx, ty);
            const float z = b.depth[i];
            if (!std::isfinite(z)) continue;
            const glm::vec3 p = b.position[i], n = b.normal[i];
            // The radius projected at this depth, in texels.
            const float radiusTexels =
                std::min(o.maxRadiusPixels, o.radius * camera.pixelsPerScreenUnit() / z) *
                texelsPerPixel;
            if (radiusTexels < 1.0f) continue;
            const float stepTexels = radiusTexels / float(steps + 1);
            const int px = tx / b.perPixel, py = ty / b.perPixel;
            const std::uint32_t h = hash4(o.seed, std::uint32_t(px + b.window.min.x),
                                          std::uint32_t(py + b.window.min.y), 0xA0u);
            const float rotation = unitFloat(h) * 2 * kPi / float(dirs);
            float occlusion = 0;
            for (int d = 0; d < dirs; ++d) {
                const float angle = rotation + 2 * kPi * float(d) / float(dirs);
                const float dx = std::cos(angle), dy = std::sin(angle);
                const float jitter =
                    unitFloat(hash4(h, std::uint32_t(d), std::uint32_t(tx % b.perPixel),
                                    std::uint32_t(ty % b.perPixel)));
                float horizon =
                    sinBias; // sin of the highest elevation above the tangent plane so far
                float sum = 0;
                for (int s = 0; s < steps; ++s) {
                    const float r = (float(s) + jitter) * stepTexels + 1.0f;
                    const int sx = int(std::lround(float(tx) + dx * r)),
                              sy = int(std::lround(float(ty) + dy * r));
                    if (sx < 0 || sy < 0 || sx >= b.width || sy >= b.height) break;
                    const std::size_t j = b.index(sx, sy);
                    if (!std::isfinite(b.depth[j])) continue;
                    const glm::vec3 v = b.position[j] - p;
                    const float len = glm::length(v);
                    if (len <= 1e-6f || len > o.radius) continue;
                    const float elevation = glm::dot(n, v) / len;
                    if (elevation > horizon) {
                        const float rr = len / o.radius;
                        sum += (1 - rr * rr) * (elevation - horizon);
                        horizon = elevation;
                    }
                }
                occlusion += sum;
            }
            ao[i] = std::clamp(1.0f - occlusion / float(dirs), 0.0f, 1.0f);
        }
    });
    if (!o.blur || o.blurRadius <= 0) return ao;
    // Separable cross-bilateral blur: Gaussian in texels, weighted down across depth and normal
    // discontinuities so occlusion does not bleed over silhouettes.
    const int radius = o.blurRadius;
    const float sigma = std::max(1.0f, radius / 2.0f);
    auto pass = [&](const std::vector<float>& in, bool horizontal) {
        std::vector<float> out(in.size(), 1.0f);
        forRows(b.height, o.threads, [&](int ty) {
            for (int tx = 0; tx < b.width; ++tx) {
                const std::size_t i = b.index(tx, ty);
                const float z = b.depth[i];
                if (!std::isfinite(z)) continue;
                float wsum = 0, vsum = 0;
                for (int k = -radius; k <= radius; ++k) {
                    const int x = horizontal ? tx + k : tx, y = horizontal ? ty : ty + k;
                    if (x < 0 || y < 0 || x >= b.width || y >= b.height) continue;
                    const std::size_t j = b.index(x, y);
                    if (!std::isfinite(b.depth[j])) continue;
                    const float dz = (b.depth[j] - z) / (0.02f * z);
                    const float w = std::exp(-0.5f * float(k * k) / (sigma * sigma) - dz * dz) *
                                    std::max(0.0f, glm::dot(b.normal[i], b.normal[j]));
                    wsum += w, vsum += w * in[j];
                }
                out[i] = wsum > 0 ? vsum / wsum : in[i];
            }
        });
        return out;
    };
    return pass(pass(ao, true), false);
}

std::vector<float> rayTracedAoBuffer(const SubpixelBuffer& b, const RayTracer& tracer, float radius,
                                     int rays, std::uint32_t seed, int threads) {
    std::vector<float> ao(b.depth.size(), 1.0f);
    const int side = std::max(1, int(std::sqrt(float(rays))));
    forRows(b.height, threads, [&](int ty) {
        for (int tx = 0; tx < b.width; ++tx) {
            const std::size_t i = b.index(tx, ty);
            if (!std::isfinite(b.depth[i])) continue;
            const glm::vec3 n = b.normal[i], p = b.position[i];
            const float sign = std::copysign(1.0f, n.z), a = -1.0f / (sign + n.z),
                        c = n.x * n.y * a;
            const glm::vec3 t(1 + sign * n.x * n.x * a, sign * c, -sign * n.x),
                bt(c, sign + n.y * n.y * a, -n.y);
            const float eps =
                1e-4f * std::max(1.0f, std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
            int open = 0;
            for (int k = 0; k < rays; ++k) {
                const std::uint32_t h =
                    hash4(seed, std::uint32_t(tx), std::uint32_t(ty), std::uint32_t(k));
                const float u1 = (float(k % side) + unitFloat(h)) / float(side);
                const float u2 =
                    (float((k / side) % side) + unitFloat(hash4(h, 1u, 2u, 3u))) / float(side);
                const float r = std::sqrt(u1), phi = 2 * kPi * u2;
                const glm::vec3 d = t * (r * std::cos(phi)) + bt * (r * std::sin(phi)) +
                                    n * std::sqrt(std::max(0.0f, 1 - u1));
                SurfaceHit hit;
                if (!tracer.nearestHit(p + n * eps, d, eps, radius, b.time[i], hit)) ++open;
            }
            ao[i] = float(open) / float(rays);
        }
    });
    return ao;
}

float aoUnderMask(const SubpixelBuffer& b, const std::vector<float>& ao, int x, int y,
                  deep::Mask mask) {
    const int px = x - b.window.min.x, py = y - b.window.min.y;
    const deep::Mask m = mask == 0 ? ~deep::Mask(0) : mask;
    const int scale = 8 / b.perPixel;
    float sum = 0;
    int count = 0;
    for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
            if (!((m >> (sy * 8 + sx)) & 1u)) continue;
            const int tx = px * b.perPixel + sx / scale, ty = py * b.perPixel + (7 - sy) / scale;
            sum += ao[b.index(tx, ty)];
            ++count;
        }
    return count ? sum / float(count) : 1.0f;
}

float aoAtRaster(const SubpixelBuffer& b, const std::vector<float>& ao, float x, float y) {
    const int tx = int(std::floor((x - float(b.window.min.x)) * float(b.perPixel)));
    const int ty = int(std::floor((y - float(b.window.min.y)) * float(b.perPixel)));
    if (tx < 0 || ty < 0 || tx >= b.width || ty >= b.height) return 1.0f;
    return ao[b.index(tx, ty)];
}

} // namespace render
