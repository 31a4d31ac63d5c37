// Horizon-based ambient occlusion (Bavoil and Sainz 2008) from the renderer's own buffers: the
// nearest surface (depth, normal, position) of one camera sample a texel, at 1, 2, 4 or 8 texels
// a pixel side (1, the default, is the screen-space method at pixel resolution; 8 is one texel a
// subpixel), so a deep sample's AO is the mean over the texels its mask covers.
//
// For each texel: `directions` screen directions (rotated per pixel by a hashed angle), each
// marched in `steps` jittered steps out to the projection of `radius` (capped at
// maxRadiusPixels); in the direction's slice (the plane through the eye holding the screen
// line) elevations are measured from the image plane towards the eye, the horizon starts at the
// tangent's elevation plus the angle bias and rises as samples are found above it, and each rise
// adds W(r) (sin h - sin h_previous), W(r) = 1 - r^2.
// AO = 1 - the mean over directions. An optional cross-bilateral blur (depth- and normal-aware)
// smooths the noise. HBAO estimates an attenuated obscurance, 1 - (1/2pi) times the integral of
// W(r) over the occluded solid angle (uniform, not cosine-weighted): rayTracedAoBuffer computes
// that quantity too (AoQuantity::Obscurance), and heightfieldObscuranceBuffer the same against the
// depth buffer alone (what a screen-space method can see at best).
#pragma once

#include "camera_model.h"
#include "ray_tracer.h"
#include "sample_pattern.h"

#include <deep/deep_image.h>

#include <cstdint>
#include <vector>

namespace render {

class Shader;

/// The nearest surface seen by one camera sample a texel of a window, texel (x, y) = column x,
/// row y counted downwards (raster order), `perPixel` texels a pixel side (1, 2, 4 or 8).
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

/// Traces the nearest hit of one camera sample per texel: the 64-sample pattern's sample of the
/// texel's subpixel at 8 texels a pixel, of the lower-left subpixel of each 2x2 block at 4, of the
/// block's centre subpixel at 2 and 1. Throws std::invalid_argument for another texelsPerPixel.
SubpixelBuffer buildSubpixelBuffer(const RayTracer& tracer, const CameraModel& camera,
                                   const SamplePattern& pattern64, const deep::Box2i& window,
                                   int texelsPerPixel, int threads = 0);

struct HbaoOptions {
    int directions = 8;
    int steps = 8;
    float radius = 1.0f; ///< scene units
    float maxRadiusPixels = 48.0f;
    float angleBiasDegrees = 10.0f;
    bool blur = true;
    int blurRadius = 4;     ///< texels
    int texelsPerPixel = 1; ///< of the buffer: 1 (pixel resolution), 2, 4 or 8 (subpixels)
    std::uint32_t seed = 0;
    int threads = 0;
};

/// HBAO of every texel of `buffer` (1 where nothing is hit).
std::vector<float> computeHbao(const SubpixelBuffer& buffer, const CameraModel& camera,
                               const HbaoOptions& options);

/// What a ray-traced AO estimates: Visibility, the fraction of cosine-weighted rays that reach
/// `radius` unhit (the renderer's AO); Obscurance, 1 - the mean over uniform hemisphere rays of
/// W(t / radius) = 1 - (t / radius)^2 at the first hit t (0 for a miss), what HBAO estimates.
enum class AoQuantity { Visibility, Obscurance };

/// Ray-traced AO of every texel: `rays` stratified rays out to `radius`.
std::vector<float> rayTracedAoBuffer(const SubpixelBuffer& buffer, const RayTracer& tracer,
                                     float radius, int rays, std::uint32_t seed, int threads = 0,
                                     AoQuantity quantity = AoQuantity::Visibility);

/// Obscurance (as AoQuantity::Obscurance) of every texel of `buffer` with occluders taken from
/// `depthBuffer` alone: a ray is hit at the first of `steps` points out to `radius` that projects
/// (pinhole) behind the depth there, the depth buffer read as an infinitely thick heightfield.
std::vector<float> heightfieldObscuranceBuffer(const SubpixelBuffer& buffer,
                                               const SubpixelBuffer& depthBuffer,
                                               const CameraModel& camera, float radius, int rays,
                                               int steps, std::uint32_t seed, int threads = 0);

/// Mean of `ao` (a full- or half-resolution buffer over buffer.window) over the subpixels of
/// `mask` in pixel (x, y).
float aoUnderMask(const SubpixelBuffer& buffer, const std::vector<float>& ao, int x, int y,
                  deep::Mask mask);

/// `ao` at raster point (x, y) (the texel under it; 1 outside the buffer).
float aoAtRaster(const SubpixelBuffer& buffer, const std::vector<float>& ao, float x, float y);

} // namespace render
