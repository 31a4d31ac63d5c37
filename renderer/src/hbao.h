// Horizon-based ambient occlusion (Bavoil and Sainz 2008) from the renderer's own subpixel
// buffers: the nearest surface of each of the 64 subpixels of every pixel (depth and normal),
// so a deep sample's AO is the mean over the subpixels its mask covers.
//
// For each texel: `directions` screen directions (rotated per pixel by a hashed angle), each
// marched in `steps` jittered steps out to the projection of `radius` (capped at
// maxRadiusPixels); along a direction the horizon rises as samples are found above the tangent
// plane, and each rise adds W(r) (sin h - sin h_previous), W(r) = 1 - r^2, above the angle bias.
// AO = 1 - the mean over directions. An optional cross-bilateral blur (depth- and normal-aware)
// smooths the noise; the half-resolution option computes it on 4x4 texels a pixel and upsamples.
#pragma once

#include "camera_model.h"
#include "ray_tracer.h"
#include "sample_pattern.h"

#include <deep/deep_image.h>

#include <cstdint>
#include <vector>

namespace render {

class Shader;

/// The nearest surface seen by each subpixel of a window, texel (x, y) = subpixel column x,
/// row y counted downwards (raster order), `perPixel` texels a pixel side (8, or 4 at half).
struct SubpixelBuffer {
    deep::Box2i window; ///< pixels covered
    int perPixel = 8;
    int width = 0, height = 0;       ///< texels
    std::vector<float> depth;        ///< view-axis depth; +inf where nothing is hit
    std::vector<glm::vec3> normal;   ///< world normal, facing the camera
    std::vector<glm::vec3> position; ///< world position
    std::vector<float> time;         ///< the camera sample's frame time
    std::size_t index(int x, int y) const {
        return std::size_t(y) * std::size_t(width) + std::size_t(x);
    }
};

/// Traces the nearest hit of one camera sample per texel (the ray mode's samples at full
/// resolution; the centre sample of each 2x2 block at half).
SubpixelBuffer buildSubpixelBuffer(const RayTracer& tracer, const CameraModel& camera,
                                   const SamplePattern& pattern64, const deep::Box2i& window,
                                   bool halfResolution, int threads = 0);

struct HbaoOptions {
    int directions = 8;
    int steps = 8;
    float radius = 1.0f; ///< scene units
    float maxRadiusPixels = 48.0f;
    float angleBiasDegrees = 10.0f;
    bool blur = true;
    int blurRadius = 4; ///< texels
    bool halfResolution = false;
    std::uint32_t seed = 0;
    int threads = 0;
};

/// HBAO of every texel of `buffer` (1 where nothing is hit).
std::vector<float> computeHbao(const SubpixelBuffer& buffer, const CameraModel& camera,
                               const HbaoOptions& options);

/// Ray-traced AO of every texel (the reference): `rays` cosine-weighted rays out to `radius`.
std::vector<float> rayTracedAoBuffer(const SubpixelBuffer& buffer, const RayTracer& tracer,
                                     float radius, int rays, std::uint32_t seed, int threads = 0);

/// Mean of `ao` (a full- or half-resolution buffer over buffer.window) over the subpixels of
/// `mask` in pixel (x, y).
float aoUnderMask(const SubpixelBuffer& buffer, const std::vector<float>& ao, int x, int y,
                  deep::Mask mask);

/// `ao` at raster point (x, y) (the texel under it; 1 outside the buffer).
float aoAtRaster(const SubpixelBuffer& buffer, const std::vector<float>& ao, float x, float y);

} // namespace render
