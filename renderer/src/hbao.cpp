#include "hbao.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

// An orthonormal tangent frame (t, bt) of unit normal n.
void tangentFrame(const glm::vec3& n, glm::vec3& t, glm::vec3& bt) {
    const float sign = std::copysign(1.0f, n.z), a = -1.0f / (sign + n.z), c = n.x * n.y * a;
    t = glm::vec3(1 + sign * n.x * n.x * a, sign * c, -sign * n.x);
    bt = glm::vec3(c, sign + n.y * n.y * a, -n.y);
}

// Ray k of `rays` stratified over the hemisphere of n: cosine-weighted, or uniform in solid angle.
glm::vec3 hemisphereRay(const glm::vec3& n, const glm::vec3& t, const glm::vec3& bt, int k,
                        int side, std::uint32_t h, bool cosine) {
    const float u1 = (float(k % side) + unitFloat(h)) / float(side);
    const float u2 = (float((k / side) % side) + unitFloat(hash4(h, 1u, 2u, 3u))) / float(side);
    const float phi = 2 * kPi * u2;
    // Cosine: sin^2 theta = u1; uniform: cos theta = u1.
    const float sinTheta = cosine ? std::sqrt(u1) : std::sqrt(std::max(0.0f, 1 - u1 * u1));
    const float cosTheta = cosine ? std::sqrt(std::max(0.0f, 1 - u1)) : u1;
    return t * (sinTheta * std::cos(phi)) + bt * (sinTheta * std::sin(phi)) + n * cosTheta;
}

float selfOffset(const glm::vec3& p) {
    return 1e-4f * std::max(1.0f, std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
}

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
                                   int texelsPerPixel, int threads) {
    if (texelsPerPixel != 1 && texelsPerPixel != 2 && texelsPerPixel != 4 && texelsPerPixel != 8)
        throw std::invalid_argument("HBAO buffer: texels a pixel must be 1, 2, 4 or 8, not " +
                                    std::to_string(texelsPerPixel));
    SubpixelBuffer b;
    b.window = window;
    b.perPixel = texelsPerPixel;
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
            // The 64-sample pattern's ray of this subpixel (at 4: of the block's lower-left; at
            // 2 and 1: of its centre). The pattern's sy counts from the bottom.
            const int scale = 8 / b.perPixel, inBlock = scale == 2 ? 0 : scale / 2;
            const int subX = sx * scale + inBlock,
                      subY = 7 - (syDown * scale + (scale == 2 ? 1 : scale / 2));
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
    const float sinBias = std::sin(glm::radians(o.angleBiasDegrees)),
                cosBias = std::cos(glm::radians(o.angleBiasDegrees));
    const float radius2 = o.radius * o.radius;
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
            // Elevations are measured in each direction's slice, the plane through the eye that
            // holds the screen line: from the image plane towards the eye (V), as Bavoil and
            // Sainz do, so that the slices together cover the whole sphere about V; the surface
            // counts from its tangent's elevation t in the slice. (Elevations above the tangent
            // plane in slices that do not hold the normal cannot reach 90 degrees, and left
            // grazing surfaces nearly unoccluded.)
            const glm::vec3 V = glm::normalize(camera.origin() - p);
            const glm::vec3 raster = camera.project(p, 0, 0);
            const glm::vec3 d0 = camera.ray(raster.x, raster.y, 0, 0).direction;
            const float nV = glm::dot(n, V);
            float occlusion = 0;
            for (int d = 0; d < dirs; ++d) {
                const float angle = rotation + 2 * kPi * float(d) / float(dirs);
                const float dx = std::cos(angle), dy = std::sin(angle);
                const float jitter =
                    unitFloat(hash4(h, std::uint32_t(d), std::uint32_t(tx % b.perPixel),
                                    std::uint32_t(ty % b.perPixel)));
                const glm::vec3 d1 =
                    camera.ray(raster.x + dx / texelsPerPixel, raster.y + dy / texelsPerPixel, 0, 0)
                        .direction;
                glm::vec3 D = glm::cross(glm::cross(d0, d1), V);
                const float dl = glm::length(D);
                if (!(dl > 0)) continue;
                D /= dl;
                if (glm::dot(D, d1 - d0) < 0) D = -D;
                const float nD = glm::dot(n, D), h2 = nD * nD + nV * nV;
                if (!(h2 > 1e-12f)) continue;
                // The tangent's elevation t in the slice: sin t = st, cos t = ct.
                const float st = -nD / std::sqrt(h2), ct = nV / std::sqrt(h2);
                // sin of the highest elevation so far (the tangent's, raised by the bias)
                float horizon =
                    ct * cosBias - st * sinBias < 0 ? 1.0f : st * cosBias + ct * sinBias;
                float sum = 0;
                for (int s = 0; s < steps; ++s) {
                    const float r = (float(s) + jitter) * stepTexels + 1.0f;
                    const int sx = int(std::floor(float(tx) + dx * r + 0.5f)),
                              sy = int(std::floor(float(ty) + dy * r + 0.5f));
                    if (sx < 0 || sy < 0 || sx >= b.width || sy >= b.height) break;
                    const std::size_t j = b.index(sx, sy);
                    if (!std::isfinite(b.depth[j])) continue;
                    const glm::vec3 v = b.position[j] - p;
                    const float len2 = glm::dot(v, v);
                    if (len2 <= 1e-12f || len2 > radius2) continue;
                    const float vn = glm::dot(n, v);
                    if (vn <= 0) continue; // below the tangent plane
                    // The sample's texel is off the screen line (rounding, jittered camera
                    // samples): its angle x above the tangent in its own slice (elevation a,
                    // tangent ts there) is carried over, elevation = sin(t + x).
                    const float vV = glm::dot(V, v), il2 = len2 - vV * vV;
                    if (!(il2 > 1e-12f * len2)) continue;
                    const float nSil = vn - nV * vV; // n . (the part of v in the image plane)
                    const float lenH = std::sqrt(len2 * (nSil * nSil + nV * nV * il2));
                    const float sinX = std::sqrt(il2) * vn / lenH,
                                cosX = (nV * il2 - vV * nSil) / lenH;
                    const float elevation =
                        ct * cosX - st * sinX < 0 ? 1.0f : st * cosX + ct * sinX;
                    if (elevation > horizon) {
                        sum += (1 - len2 / radius2) * (elevation - horizon);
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
                                     int rays, std::uint32_t seed, int threads,
                                     AoQuantity quantity) {
    std::vector<float> ao(b.depth.size(), 1.0f);
    const int side = std::max(1, int(std::sqrt(float(rays))));
    const bool cosine = quantity == AoQuantity::Visibility;
    forRows(b.height, threads, [&](int ty) {
        for (int tx = 0; tx < b.width; ++tx) {
            const std::size_t i = b.index(tx, ty);
            if (!std::isfinite(b.depth[i])) continue;
            const glm::vec3 n = b.normal[i], p = b.position[i];
            glm::vec3 t, bt;
            tangentFrame(n, t, bt);
            const float eps = selfOffset(p);
            double open = 0;
            for (int k = 0; k < rays; ++k) {
                const std::uint32_t h =
                    hash4(seed, std::uint32_t(tx), std::uint32_t(ty), std::uint32_t(k));
                const glm::vec3 d = hemisphereRay(n, t, bt, k, side, h, cosine);
                SurfaceHit hit;
                if (!tracer.nearestHit(p + n * eps, d, eps, radius, b.time[i], hit))
                    open += 1;
                else if (!cosine) {
                    const float r = hit.t / radius;
                    open += r * r; // 1 - W(r)
                }
            }
            ao[i] = float(open / double(rays));
        }
    });
    return ao;
}

std::vector<float> heightfieldObscuranceBuffer(const SubpixelBuffer& b, const SubpixelBuffer& hf,
                                               const CameraModel& camera, float radius, int rays,
                                               int steps, std::uint32_t seed, int threads) {
    std::vector<float> ao(b.depth.size(), 1.0f);
    const int side = std::max(1, int(std::sqrt(float(rays))));
    steps = std::max(1, steps);
    const float tolerance = 0.02f * radius; // depth a marched point must lie behind the surface
    forRows(b.height, threads, [&](int ty) {
        for (int tx = 0; tx < b.width; ++tx) {
            const std::size_t i = b.index(tx, ty);
            if (!std::isfinite(b.depth[i])) continue;
            const glm::vec3 n = b.normal[i], p = b.position[i] + n * selfOffset(b.position[i]);
            glm::vec3 t, bt;
            tangentFrame(n, t, bt);
            double open = 0;
            for (int k = 0; k < rays; ++k) {
                const std::uint32_t h =
                    hash4(seed, std::uint32_t(tx), std::uint32_t(ty), std::uint32_t(k));
                const glm::vec3 d = hemisphereRay(n, t, bt, k, side, h, false);
                const float jitter = unitFloat(hash4(h, 7u, 11u, 13u));
                float weight = 1; // 1 - W(r) of the first hit; 1 for none
                for (int s = 0; s < steps; ++s) {
                    const float r = (float(s) + jitter) / float(steps);
                    const glm::vec3 q = camera.project(p + d * (r * radius), 0, 0);
                    if (q.z <= 0) break;
                    const int x =
                        int(std::floor((q.x - float(hf.window.min.x)) * float(hf.perPixel)));
                    const int y =
                        int(std::floor((q.y - float(hf.window.min.y)) * float(hf.perPixel)));
                    if (x < 0 || y < 0 || x >= hf.width || y >= hf.height) continue;
                    const float z = hf.depth[hf.index(x, y)];
                    if (std::isfinite(z) && q.z > z + tolerance) {
                        weight = r * r;
                        break;
                    }
                }
                open += weight;
            }
            ao[i] = float(open / double(rays));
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
