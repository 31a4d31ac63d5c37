// samples/scenes/everything.json, the scene that combines every renderer feature (PBR metal and
// dielectric, ambient occlusion on the environment term, a fog box lit by a spot projecting a
// texture, volumetric shadows, a matte object, a lat-long environment), rendered deep in both
// visibility modes, written to a deep EXR and read back, flattened with libdeep and compared with
// the renderer's conventional render (renderFlat); then each effect is checked at pixels picked
// from the scene's own geometry.
#include "camera_model.h"
#include "render.h"
#include "scene_json.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace render {
namespace {

// Test resolution and camera samples: about 2 s a render on one core. 16 samples a pixel cover
// 2x2-subpixel blocks; the masks stay 8x8.
constexpr int kWidth = 96, kHeight = 54, kSamples = 16;

Scene everythingScene() {
    Scene s = loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/everything.json");
    s.camera.width = kWidth;
    s.camera.height = kHeight;
    return s;
}

RenderOptions optionsFor(VisibilityMode mode) {
    RenderOptions o;
    o.mode = mode;
    o.samplesPerPixel = kSamples;
    o.aovs = parseAovs("id,ao,volume");
    return o;
}

const Object& objectNamed(const Scene& scene, const std::string& name) {
    for (const Object& o : scene.objects)
        if (o.name == name) return o;
    throw std::runtime_error("everything.json has no object " + name);
}

glm::vec3 centreOf(const Object& o) {
    return glm::vec3(o.openTransform[3]);
}

struct Pixel {
    int x, y;
};
Pixel pixelOf(const CameraModel& cam, const glm::vec3& p) {
    const glm::vec3 r = cam.project(p, 0, 0);
    const Pixel px{int(std::floor(r.x)), int(std::floor(r.y))};
    // One pixel of margin: the checks look at the neighbours too.
    if (r.z <= 0 || px.x < 1 || px.y < 1 || px.x >= kWidth - 1 || px.y >= kHeight - 1)
        throw std::runtime_error("a picked point is outside the frame");
    return px;
}

// Mean and largest |a - b| over the pixels, for one channel of two flat images.
struct Difference {
    double mean = 0, max = 0;
    double relativeMax = 0; ///< the largest |a - b| / max(1, |b|)
};
Difference difference(const deep::FlatImage& a, const deep::FlatImage& b, const char* channel) {
    const float* pa = a.plane(a.findChannel(channel));
    const float* pb = b.plane(b.findChannel(channel));
    Difference d;
    for (std::size_t i = 0; i < a.pixelCount(); ++i) {
        const double e = std::abs(double(pa[i]) - double(pb[i]));
        d.mean += e, d.max = std::max(d.max, e);
        d.relativeMax = std::max(d.relativeMax, e / std::max(1.0, std::abs(double(pb[i]))));
    }
    d.mean /= double(a.pixelCount());
    return d;
}

// The ambient occlusion of object `id` in pixel (x, y): its samples' premultiplied ao over their
// alpha, weighted by coverage; -1 when the object has no sample there.
double aoOf(const deep::DeepImage& image, int x, int y, std::uint32_t id) {
    const int ao = image.findChannel("ao"), a = image.findChannel("A"),
              idc = image.findChannel("id");
    double sumAo = 0, sumAlpha = 0;
    const deep::SampleRange r = image.samples(x, y);
    for (std::size_t i = r.begin; i < r.end(); ++i) {
        if (image.uintData(idc)[i] != id || !(image.flags()[i] & deep::kFlagHardSurface)) continue;
        const double bits = deep::bitCount(image.masks()[i]);
        sumAo += bits * image.channelData(ao)[i];
        sumAlpha += bits * image.channelData(a)[i];
    }
    return sumAlpha > 0 ? sumAo / sumAlpha : -1.0;
}

// Ray parameter where o + t d enters the axis-aligned box [lo, hi] (slab test).
float boxEntry(const glm::vec3& o, const glm::vec3& d, const glm::vec3& lo, const glm::vec3& hi) {
    float t0 = 0, t1 = HUGE_VALF;
    for (int k = 0; k < 3; ++k) {
        const float a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
        t0 = std::max(t0, std::min(a, b)), t1 = std::min(t1, std::max(a, b));
    }
    return t0 <= t1 ? t0 : HUGE_VALF;
}

// Nearest ray parameter where o + t d meets the sphere (c, r); inf when it misses.
float sphereHit(const glm::vec3& o, const glm::vec3& d, const glm::vec3& c, float r) {
    const glm::vec3 oc = o - c;
    const float a = glm::dot(d, d), b = glm::dot(oc, d), q = glm::dot(oc, oc) - r * r;
    const float disc = b * b - a * q;
    return disc < 0 ? HUGE_VALF : (-b - std::sqrt(disc)) / a;
}

float degreesBetween(const glm::vec3& a, const glm::vec3& b) {
    return glm::degrees(
        std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0f, 1.0f)));
}

class EverythingScene : public ::testing::TestWithParam<VisibilityMode> {};

TEST_P(EverythingScene, DeepFlattensToTheFlatRenderAndEveryEffectIsThere) {
    const VisibilityMode mode = GetParam();
    const Scene scene = everythingScene();
    const RenderOptions options = optionsFor(mode);

    // Deep render (default collapse) -> deep EXR -> read back -> libdeep flatten.
    const char* name = mode == VisibilityMode::Ray ? "ray" : "reyes";
    const deep::DeepImage rendered = renderDeep(scene, options);
    const std::string path = ::testing::TempDir() + "/everything_" + name + ".exr";
    deep::writeDeepImage(path, rendered);
    const deep::DeepImage image = deep::readDeepImage(path);
    ASSERT_EQ(image.sampleCount(), rendered.sampleCount());
    const deep::FlatImage flat = deep::flatten(image);
    // The same render with the exact collapse (flatten(collapse(x)) == flatten(x); the volume
    // segments stay on each ray's own cuts), and the conventional render (ray mode: every ray's
    // hits composited, rays averaged; renderFlat has no micropolygon mode).
    RenderOptions exactOptions = options;
    exactOptions.collapse = RenderOptions::exactCollapse();
    const deep::DeepImage exactImage = renderDeep(scene, exactOptions);
    const deep::FlatImage exact = deep::flatten(exactImage);
    const deep::FlatImage reference = renderFlat(scene, options);
    const double pixels = double(image.pixelCount());
    std::size_t volumeSamples = 0;
    for (std::size_t i = 0; i < image.sampleCount(); ++i)
        volumeSamples += (image.flags()[i] & deep::kFlagHardSurface) ? 0 : 1;
    std::printf("%s: %.2f samples a pixel (%.2f volumetric; exact collapse %.1f)\n", name,
                double(image.sampleCount()) / pixels, double(volumeSamples) / pixels,
                double(exactImage.sampleCount()) / pixels);
    // The media's segments on one depth grid a pixel (volume_grid.h) merge across rays: 6.5
    // volumetric samples a pixel here, 34 on each ray's own cuts; 8.8 in all, 48 without it.
    EXPECT_LT(double(volumeSamples) / pixels, 10.0);
    EXPECT_LT(double(image.sampleCount()) / pixels, 14.0);

    for (const char* c : {"R", "G", "B", "A"}) {
        const bool alpha = c[0] == 'A';
        const Difference collapse = difference(flat, exact, c), d = difference(flat, reference, c),
                         e = difference(exact, reference, c);
        std::printf("  %s: default vs exact collapse mean %.3g max %.3g (relative %.3g); vs flat: "
                    "default mean %.3g max %.3g, exact mean %.3g max %.3g\n",
                    c, collapse.mean, collapse.max, collapse.relativeMax, d.mean, d.max, e.mean,
                    e.max);
        // What the default collapse costs (docs/collapse.md): hits within 1% of depth and 0.01 of
        // alpha merge, colour averaged. Alpha is bounded by one alpha tolerance a merged layer
        // (0.01; measured 9e-4). The averaged colour is exact where the transmittance in front
        // is the same over the merged subpixels, and unbounded where it is not: at the gold
        // box's corners a ray's entry and exit hits lie within 1% and a hidden face merges with
        // a visible one (max 0.07 there with the fog taken out of the scene; with the fog 0.035),
        // and the chrome ball's highlight (27) moves by 0.2%. So colour: mean 2e-4 (measured
        // 5.8e-5), max 10% of max(1, value).
        EXPECT_LT(collapse.mean, alpha ? 1e-4 : 2e-4) << c;
        if (alpha)
            EXPECT_LT(collapse.max, 1e-2);
        else
            EXPECT_LT(collapse.relativeMax, 0.1) << c;
        if (mode == VisibilityMode::Ray) {
            // Ray mode renders the reference's own hits: the exact collapse matches to float
            // rounding (2e-6 of max(1, value), as on the other scenes; measured 1.2e-7), so the
            // default collapse differs from the reference by the cost above.
            EXPECT_LT(e.relativeMax, 2e-6) << c;
        } else {
            // Micropolygons against ray tracing: shading at grid vertices, interpolated, blurs
            // the gobo's edges on the floor, and the chrome ball's highlight of the spot, far
            // narrower than a pixel, differs by up to 16.5 (widened at the vertices; the
            // reference's own camera samples alias it: docs/results/reyes-highlights.md); mean
            // measured 7.4e-3 in red (6e-3 without the widening).
            EXPECT_LT(e.mean, 1e-2) << c;
        }
    }
    if (mode == VisibilityMode::Ray) {
        // The depth grid alone: with it on but a collapse that merges only equal values (alpha
        // and colour tolerance 0), the flatten is the reference's within 1e-4 of colour (the
        // per-ray segments split and composited per bin, in float) and 2e-3 of alpha (hits of equal
        // value merged across depth into thick samples, e.g. the matte's, which the event bin's
        // volume overlaps; measured 5e-5 and 8.4e-4).
        RenderOptions tight = exactOptions;
        tight.collapse.depthTolerance = 0.01f;
        tight.collapse.depthRelative = true;
        const deep::FlatImage gridOnly = deep::flatten(renderDeep(scene, tight));
        for (const char* c : {"R", "G", "B", "A"}) {
            const Difference d = difference(gridOnly, reference, c);
            std::printf("  %s: depth grid, equal-value collapse vs flat: mean %.3g max %.3g\n", c,
                        d.mean, d.max);
            EXPECT_LT(d.relativeMax, c[0] == 'A' ? 2e-3 : 1e-4) << c;
        }
    }

    const CameraModel cam(scene.camera);
    const int R = flat.findChannel("R"), A = flat.findChannel("A"),
              vR = flat.findChannel("volume.R"), vB = flat.findChannel("volume.B");
    ASSERT_GE(vR, 0);
    ASSERT_GE(vB, 0);

    // The matte object holds out: where it covers the pixel, the pixel is only the fog in front
    // of it (its colour is the fog's, the volume AOV; its alpha is the fog's opacity along the
    // path from the box's face to the sphere, 1 - exp(-sigma_t L)).
    const Object& matte = objectNamed(scene, "holdout");
    ASSERT_TRUE(matte.matte);
    const Medium& fog = scene.media.at(0);
    const glm::vec3 fogCentre(fog.transform[3]), fogHalf(fog.size * 0.5);
    const float sigmaT = float(fog.scattering.x + fog.absorption.x);
    {
        const Pixel p = pixelOf(cam, centreOf(matte));
        const Ray ray = cam.ray(float(p.x) + 0.5f, float(p.y) + 0.5f, 0, 0);
        const float tIn =
            boxEntry(ray.origin, ray.direction, fogCentre - fogHalf, fogCentre + fogHalf);
        const float tHit =
            sphereHit(ray.origin, ray.direction, centreOf(matte), float(matte.shape.radius));
        ASSERT_LT(tIn, tHit);
        const double expected = 1.0 - std::exp(-sigmaT * (tHit - tIn) * glm::length(ray.direction));
        std::printf("  matte pixel %d,%d: A %.5f (fog in front %.5f), R %.5f volume.R %.5f\n", p.x,
                    p.y, flat.at(A, p.x, p.y), expected, flat.at(R, p.x, p.y),
                    flat.at(vR, p.x, p.y));
        EXPECT_NEAR(flat.at(A, p.x, p.y), expected, 2e-3);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                for (const char* c : {"R", "G", "B"}) {
                    const int x = p.x + dx, y = p.y + dy;
                    EXPECT_NEAR(flat.at(flat.findChannel(c), x, y),
                                flat.at(flat.findChannel(std::string("volume.") + c), x, y), 1e-5)
                        << c << " at " << x << "," << y;
                }
    }

    // Volumetric shadow: below the floating ball, along the axis from the spot through the ball,
    // the fog is in the ball's shadow; the same distance to the side it is lit. Blue compares
    // them: both of the gobo's colours have blue 0.6, so the texture does not differ there.
    {
        const Light& spot = scene.lights.at(0);
        const Object& ball = objectNamed(scene, "plastic_ball");
        const glm::vec3 l(spot.position), c = centreOf(ball), u = glm::normalize(c - l);
        const glm::vec3 shadowed = c + u * 1.0f;
        const glm::vec3 side = glm::normalize(glm::cross(u, cam.forward()));
        const glm::vec3 lit = shadowed + side * float(2.5 * ball.shape.radius);
        const float inner = float(spot.coneAngleDegrees - spot.falloffDegrees);
        ASSERT_LT(degreesBetween(shadowed - l, glm::vec3(spot.direction)), inner);
        ASSERT_LT(degreesBetween(lit - l, glm::vec3(spot.direction)), inner);
        const Pixel ps = pixelOf(cam, shadowed), pl = pixelOf(cam, lit);
        const float inShadow = flat.at(vB, ps.x, ps.y), inLight = flat.at(vB, pl.x, pl.y);
        std::printf("  fog blue: shadowed %d,%d %.4f, lit %d,%d %.4f\n", ps.x, ps.y, inShadow, pl.x,
                    pl.y, inLight);
        EXPECT_GT(inLight, 0.01f);
        EXPECT_LT(inShadow, 0.8f * inLight);
    }

    // Ambient occlusion: an "ao" channel, within [0, alpha] on every hard-surface sample
    // (premultiplied); 1 on open floor; near the chrome ball's contact point about the analytic
    // value for a sphere on a plane, 1 - (R / D)^3 (cosine-weighted solid angle; every ray
    // towards the ball meets it within the AO radius there).
    {
        const int ao = image.findChannel("ao"), a = image.findChannel("A");
        ASSERT_GE(ao, 0);
        std::size_t hard = 0, bad = 0;
        for (std::size_t i = 0; i < image.sampleCount(); ++i) {
            if (!(image.flags()[i] & deep::kFlagHardSurface)) continue;
            ++hard;
            const float v = image.channelData(ao)[i], alpha = image.channelData(a)[i];
            if (!(v >= 0.0f && v <= alpha * (1 + 1e-6f))) ++bad;
        }
        EXPECT_GT(hard, 0u);
        EXPECT_EQ(bad, 0u);
        const Object& floor = objectNamed(scene, "floor");
        const Object& chrome = objectNamed(scene, "chrome_ball");
        const float radius = float(chrome.shape.radius);
        const glm::vec3 centre = centreOf(chrome), contact = centre - glm::vec3(0, radius, 0);
        const Pixel near = pixelOf(cam, contact - glm::vec3(0.35f, 0, 0));
        const Pixel open = pixelOf(cam, glm::vec3(2.5f, 0.0f, -1.5f));
        // The analytic AO averaged over the floor the pixel's subpixels see (not the ball).
        double expected = 0;
        int floorRays = 0;
        for (int s = 0; s < 64; ++s) {
            const Ray ray = cam.ray(float(near.x) + (float(s % 8) + 0.5f) / 8,
                                    float(near.y) + (float(s / 8) + 0.5f) / 8, 0, 0);
            const float tFloor = -ray.origin.y / ray.direction.y;
            if (sphereHit(ray.origin, ray.direction, centre, radius) < tFloor) continue;
            const glm::vec3 p = ray.origin + ray.direction * tFloor;
            const float rho = std::hypot(p.x - contact.x, p.z - contact.z);
            expected += 1.0 - std::pow(radius / std::hypot(radius, rho), 3.0);
            ++floorRays;
        }
        ASSERT_GT(floorRays, 32);
        expected /= floorRays;
        const double aoNear = aoOf(image, near.x, near.y, floor.id),
                     aoOpen = aoOf(image, open.x, open.y, floor.id);
        std::printf("  floor ao: by the ball %d,%d %.3f (analytic %.3f), open %d,%d %.3f\n", near.x,
                    near.y, aoNear, expected, open.x, open.y, aoOpen);
        // 64 AO rays a pixel in ray mode (4 per camera sample), 32 per grid vertex in reyes:
        // about 0.06 of Monte Carlo noise either way.
        EXPECT_NEAR(aoNear, expected, 0.15);
        EXPECT_NEAR(aoOpen, 1.0, 1e-6);
    }
}

INSTANTIATE_TEST_SUITE_P(Render, EverythingScene,
                         ::testing::Values(VisibilityMode::Ray, VisibilityMode::Micropolygon),
                         [](const ::testing::TestParamInfo<VisibilityMode>& info) {
                             return std::string(info.param == VisibilityMode::Ray ? "Ray"
                                                                                  : "Reyes");
                         });

} // namespace
} // namespace render
