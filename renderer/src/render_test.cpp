// Analytic scenes through both visibility modes, the flat reference, crops and threads.
#include "render.h"
#include "scene_json.h"

#include <deep/error.h>
#include <deep/flatten.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

namespace render {
namespace {

constexpr double kPi = 3.14159265358979323846;

RenderOptions optionsFor(VisibilityMode mode) {
    RenderOptions o;
    o.mode = mode;
    return o;
}

class BothModes : public ::testing::TestWithParam<VisibilityMode> {};

std::string modeName(const ::testing::TestParamInfo<VisibilityMode>& info) {
    return info.param == VisibilityMode::Ray ? "Ray" : "Reyes";
}

// The union of the masks of the samples of pixel (x, y) with the given id channel value.
deep::Mask coverageMask(const deep::DeepImage& image, int x, int y) {
    deep::Mask m = 0;
    const deep::SampleRange r = image.samples(x, y);
    for (std::size_t i = r.begin; i < r.end(); ++i) m |= image.masks()[i];
    return m;
}

// A camera at the origin looking down -Z: raster x = W/2 + X/depth * W/2 for a 90 degree view.
const char* kCamera90 =
    R"("camera": {"resolution": [%d, %d], "fov": 90, "position": [0, 0, 0], "look_at": [0, 0, -1]})";

std::string camera90(int w, int h) {
    char buf[256];
    std::snprintf(buf, sizeof buf, kCamera90, w, h);
    return buf;
}

TEST_P(BothModes, QuadCoveringTheLeftHalfOfAPixelGivesTheLeft32Bits) {
    // 8 pixels wide at 90 degrees: 4 pixels a unit at depth 1, so X = 0.125 is raster x = 4.5.
    const Scene scene = parseScene("{" + camera90(8, 2) + R"(, "objects": [
        {"type": "quad", "size": [10.125, 4], "transform": {"translate": [-4.9375, 0, -1]}}]})",
                                   "t.json");
    const deep::DeepImage image = renderDeep(scene, optionsFor(GetParam()));
    for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 4; ++x)
            EXPECT_EQ(coverageMask(image, x, y), deep::kMaskFull) << x << "," << y;
        ASSERT_EQ(image.sampleCount(4, y), 1u);
        EXPECT_EQ(image.masks()[image.samples(4, y).begin], deep::kMaskLeftHalf);
        EXPECT_EQ(image.flags()[image.samples(4, y).begin], deep::kFlagHardSurface);
        EXPECT_FLOAT_EQ(image.zFront()[image.samples(4, y).begin], 1.0f);
        for (int x = 5; x < 8; ++x) EXPECT_EQ(image.sampleCount(x, y), 0u);
    }
}

TEST_P(BothModes, SphereCoverageMatchesItsAnalyticDisc) {
    const int size = 64;
    const double radius = 1, distance = 5;
    const Scene scene = parseScene("{" + camera90(size, size) + R"(, "objects": [
        {"type": "sphere", "radius": 1, "transform": {"translate": [0, 0, -5]}}]})",
                                   "t.json");
    const deep::DeepImage image = renderDeep(scene, optionsFor(GetParam()));
    // On the axis a sphere projects to a circle of screen radius R / sqrt(D^2 - R^2).
    const double ppu = size / 2.0, cx = size / 2.0, cy = size / 2.0;
    const double r = radius / std::sqrt(distance * distance - radius * radius) * ppu;
    // Pixels of slack: float rounding in ray generation and projection; micropolygons are flat
    // facets whose chords (diagonal at most sqrt(2 * rate)) fall inside the silhouette by at
    // most d^2 / (8 r) = rate / (4 r).
    const RenderOptions o = optionsFor(GetParam());
    const double eps =
        1e-3 + (GetParam() == VisibilityMode::Micropolygon ? o.shadingRate / (4 * r) : 0.0);
    int bits = 0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const deep::Mask m = coverageMask(image, x, y);
            bits += deep::bitCount(m);
            for (int sy = 0; sy < 8; ++sy)
                for (int sx = 0; sx < 8; ++sx) {
                    // The subpixel's square in raster space (sy counts up from the pixel's bottom).
                    const double x0 = x + sx / 8.0, x1 = x0 + 1 / 8.0;
                    const double y1 = y + 1 - sy / 8.0, y0 = y1 - 1 / 8.0;
                    double far = 0;
                    for (double px : {x0, x1})
                        for (double py : {y0, y1})
                            far = std::max(far, std::hypot(px - cx, py - cy));
                    const double near = std::hypot(std::max({x0 - cx, 0.0, cx - x1}),
                                                   std::max({y0 - cy, 0.0, cy - y1}));
                    const bool set = deep::testSubpixel(m, sx, sy);
                    if (far < r - eps)
                        EXPECT_TRUE(set) << "subpixel inside the disc is empty: " << x << "," << y;
                    if (near > r + eps)
                        EXPECT_FALSE(set) << "subpixel outside the disc is set: " << x << "," << y;
                }
        }
    const double area = bits / 64.0, expected = kPi * r * r;
    EXPECT_NEAR(area, expected, 0.005 * expected + 2 * kPi * r * (eps - 1e-3));
}

TEST_P(BothModes, MatteObjectCutsOutWhatIsBehindIt) {
    const Scene scene = parseScene("{" + camera90(8, 4) + R"(, "objects": [
        {"type": "quad", "size": [20, 20], "material": {"color": [1, 0.5, 0.25]}, "transform": {"translate": [0, 0, -3]}},
        {"type": "quad", "size": [10, 10], "matte": true, "transform": {"translate": [-5, 0, -2]}}]})",
                                   "t.json");
    const deep::DeepImage image = renderDeep(scene, optionsFor(GetParam()));
    const deep::FlatImage flat = deep::flatten(image);
    const int a = flat.findChannel("A"), rch = flat.findChannel("R");
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 8; ++x) {
            if (x < 4) {
                EXPECT_EQ(flat.at(a, x, y), 0.0f) << x;
                EXPECT_EQ(flat.at(rch, x, y), 0.0f) << x;
                bool matte = false;
                for (std::size_t i = image.samples(x, y).begin; i < image.samples(x, y).end(); ++i)
                    matte = matte || (image.flags()[i] & deep::kFlagMatte);
                EXPECT_TRUE(matte);
            } else {
                EXPECT_FLOAT_EQ(flat.at(a, x, y), 1.0f) << x;
                EXPECT_GT(flat.at(rch, x, y), 0.25f) << x;
            }
        }
}

TEST_P(BothModes, MovingQuadGivesALinearCoverageRamp) {
    // The quad's right edge sweeps raster x from 4 to 12 over the shutter [0, 1].
    const Scene scene =
        parseScene(R"({"camera": {"resolution": [16, 4], "fov": 90, "position": [0, 0, 0],
        "look_at": [0, 0, -1], "shutter": [0, 1]}, "objects": [
        {"type": "quad", "size": [20, 20], "transform": {"translate": [-10.5, 0, -1]},
         "motion": {"translate": [-9.5, 0, -1]}}]})",
                   "t.json");
    const deep::DeepImage image = renderDeep(scene, optionsFor(GetParam()));
    const deep::FlatImage flat = deep::flatten(image);
    const int a = flat.findChannel("A");
    // 64 samples a pixel: one in the critical eighth of the shutter per column of subpixels, so
    // a pixel may be off by a few 1/64; the ramp as a whole is tight.
    double sumError = 0;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 16; ++x) {
            const double expected = std::clamp(1.0 - (x - 4 + 0.5) / 8.0, 0.0, 1.0);
            EXPECT_NEAR(flat.at(a, x, y), expected, x < 4 || x >= 12 ? 0.0 : 3.0 / 64 + 1e-6)
                << x << "," << y;
            sumError += std::abs(flat.at(a, x, y) - expected);
        }
    EXPECT_LT(sumError / 32, 0.02); // mean over the 32 ramp pixels
}

TEST_P(BothModes, HiddenSurfacesAreKept) {
    const Scene scene = parseScene("{" + camera90(4, 4) + R"(, "objects": [
        {"type": "quad", "size": [20, 20], "transform": {"translate": [0, 0, -3]}},
        {"type": "quad", "size": [20, 20], "transform": {"translate": [0, 0, -2]}}]})",
                                   "t.json");
    const deep::DeepImage image = renderDeep(scene, optionsFor(GetParam()));
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            ASSERT_EQ(image.sampleCount(x, y), 2u);
            const auto r = image.samples(x, y);
            EXPECT_FLOAT_EQ(image.zFront()[r.begin], 2.0f);
            EXPECT_FLOAT_EQ(image.zFront()[r.begin + 1], 3.0f);
            EXPECT_EQ(image.masks()[r.begin], deep::kMaskFull);
        }
}

INSTANTIATE_TEST_SUITE_P(Render, BothModes,
                         ::testing::Values(VisibilityMode::Ray, VisibilityMode::Micropolygon),
                         modeName);

Scene sampleScene(int width, int height) {
    Scene s = loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/intersection.json");
    s.camera.width = width;
    s.camera.height = height;
    return s;
}

bool samePixels(const deep::DeepImage& a, const deep::DeepImage& b, const deep::Box2i& region) {
    if (a.channelCount() != b.channelCount()) return false;
    for (int y = region.min.y; y <= region.max.y; ++y)
        for (int x = region.min.x; x <= region.max.x; ++x) {
            const auto ra = a.samples(x, y), rb = b.samples(x, y);
            if (ra.count != rb.count) return false;
            auto same = [&](const auto* pa, const auto* pb) {
                return std::memcmp(pa + ra.begin, pb + rb.begin, ra.count * sizeof(*pa)) == 0;
            };
            if (!same(a.zFront(), b.zFront()) || !same(a.zBack(), b.zBack()) ||
                !same(a.masks(), b.masks()) || !same(a.flags(), b.flags()))
                return false;
            for (int c = 0; c < a.channelCount(); ++c) {
                if (a.channels()[std::size_t(c)].type == deep::ChannelType::Uint) {
                    if (!same(a.uintData(c), b.uintData(c))) return false;
                } else if (!same(a.channelData(c), b.channelData(c))) {
                    return false;
                }
            }
        }
    return true;
}

TEST(Render, ExactDeepFlattensToTheConventionalRender) {
    const Scene scene = sampleScene(96, 54);
    RenderOptions o;
    o.collapse = RenderOptions::exactCollapse();
    const deep::FlatImage flat = deep::flatten(renderDeep(scene, o));
    const deep::FlatImage reference = renderFlat(scene, o);
    double worst = 0;
    for (const char* name : {"R", "G", "B", "A"}) {
        const float* a = flat.plane(flat.findChannel(name));
        const float* b = reference.plane(reference.findChannel(name));
        for (std::size_t i = 0; i < reference.pixelCount(); ++i)
            worst = std::max(worst, double(std::abs(a[i] - b[i])));
    }
    EXPECT_LT(worst, 2e-6);
}

// Specular widening (RenderOptions::specularWidening) follows the normals a micropolygon spans:
// none on a flat quad, some on a sphere; ray mode shades camera samples and never widens.
TEST(Render, SpecularWideningActsOnCurvedMicropolygonsOnly) {
    auto sceneWith = [](const char* objects) {
        return parseScene(
            std::string(R"({"camera": {"resolution": [48, 27], "fov": 50, "position": [0, 2, 4],
            "look_at": [0, 0.3, 0]}, "lights": [{"type": "directional", "direction": [0.3, -1,
            0.8], "intensity": 3}], "materials": {"glossy": {"color": [0.9, 0.9, 0.9],
            "metallic": 1, "roughness": 0.08}}, "objects": [)") +
                objects + "]}",
            "t.json");
    };
    const Scene flat = sceneWith(
        R"({"type": "quad", "size": [10, 10], "material": "glossy", "transform": {"rotate": [-90, 0, 0]}})");
    const Scene ball =
        sceneWith(R"({"type": "sphere", "radius": 0.6, "material": "glossy", "transform":
        {"translate": [0, 0.6, 0]}})");
    auto render = [](const Scene& scene, VisibilityMode mode, float widening,
                     bool footprint = false) {
        RenderOptions o = optionsFor(mode);
        o.samplesPerPixel = 16;
        o.specularWidening = widening;
        o.specularFilter = footprint ? SpecularFilter::Footprint : SpecularFilter::Widen;
        return deep::flatten(renderDeep(scene, o));
    };
    auto maxDifference = [](const deep::FlatImage& a, const deep::FlatImage& b) {
        double worst = 0;
        for (const char* c : {"R", "G", "B"})
            for (std::size_t i = 0; i < a.pixelCount(); ++i)
                worst = std::max(worst, double(std::abs(a.plane(a.findChannel(c))[i] -
                                                        b.plane(b.findChannel(c))[i])));
        return worst;
    };
    EXPECT_EQ(maxDifference(render(flat, VisibilityMode::Micropolygon, 0),
                            render(flat, VisibilityMode::Micropolygon, 1)),
              0.0);
    EXPECT_EQ(maxDifference(render(flat, VisibilityMode::Micropolygon, 0),
                            render(flat, VisibilityMode::Micropolygon, 0, true)),
              0.0);
    EXPECT_EQ(maxDifference(render(ball, VisibilityMode::Ray, 0),
                            render(ball, VisibilityMode::Ray, 1, true)),
              0.0);
    EXPECT_EQ(
        maxDifference(render(ball, VisibilityMode::Ray, 0), render(ball, VisibilityMode::Ray, 1)),
        0.0);
    EXPECT_GT(maxDifference(render(ball, VisibilityMode::Micropolygon, 0),
                            render(ball, VisibilityMode::Micropolygon, 1)),
              0.01);
}

// A metallic ball of roughness 0.08 under a directional light: a highlight far narrower than a
// micropolygon at the default rate.
Scene glossyBall() {
    return parseScene(
        R"({"camera": {"resolution": [48, 27], "fov": 50, "position": [0, 2, 4],
        "look_at": [0, 0.3, 0]}, "lights": [{"type": "directional", "direction": [0.3, -1, 0.8],
        "intensity": 3}], "materials": {"glossy": {"color": [0.9, 0.9, 0.9], "metallic": 1,
        "roughness": 0.08}}, "objects": [{"type": "sphere", "radius": 0.6, "material": "glossy",
        "transform": {"translate": [0, 0.6, 0]}}]})",
        "t.json");
}

// A highlight far narrower than a micropolygon (roughness 0.08 on a ball): its energy against a
// ray render at 8 x 8 times the resolution (36.1; the 64-sample ray render has 13 to 67 over
// seeds). Averaging the lights' lobe over each vertex's normals keeps it near that at every rate;
// sampling the lobe at the vertices (no filtering) misses most of it.
TEST(Render, SpecularFootprintKeepsTheHighlightEnergyAtEveryRate) {
    const Scene ball = glossyBall();
    const double reference = 36.1;
    auto ratio = [&](float rate, bool footprint) {
        RenderOptions o = optionsFor(VisibilityMode::Micropolygon);
        o.shadingRate = rate;
        o.specularWidening = 0;
        o.specularFilter = footprint ? SpecularFilter::Footprint : SpecularFilter::Widen;
        const deep::FlatImage image = deep::flatten(renderDeep(ball, o));
        const float* r = image.plane(image.findChannel("R"));
        double sum = 0;
        for (std::size_t i = 0; i < image.pixelCount(); ++i) sum += r[i];
        return sum / reference;
    };
    double filtered = 0, point = 0;
    const float rates[] = {1.0f, 0.5f, 0.25f, 0.1f};
    for (float rate : rates) {
        const double f = ratio(rate, true);
        EXPECT_GT(f, 0.65) << rate;
        EXPECT_LT(f, 1.25) << rate;
        filtered += f / 4, point += ratio(rate, false) / 4;
    }
    EXPECT_NEAR(filtered, 1.0, 0.1);
    EXPECT_LT(point, 0.4);
}

// Highlights shaded at the camera samples (SpecularFilter::PerSample) on the ball above: the
// energy and every pixel are the ray render's at the same seed, whatever the rate (the samples
// see the sphere's own normal; the widening's energy swings with the rate, docs/results/
// reyes-highlights.md).
TEST(Render, SpecularPerSampleFollowsTheRayRenderAtEveryRate) {
    const Scene ball = glossyBall();
    for (std::uint32_t seed : {0u, 1u}) {
        RenderOptions o = optionsFor(VisibilityMode::Ray);
        o.seed = seed;
        const deep::FlatImage ray = deep::flatten(renderDeep(ball, o));
        const float* rr = ray.plane(ray.findChannel("R"));
        double rayEnergy = 0, peak = 0;
        for (std::size_t i = 0; i < ray.pixelCount(); ++i)
            rayEnergy += rr[i], peak = std::max(peak, double(rr[i]));
        for (float rate : {1.0f, 0.25f, 0.05f}) {
            o.mode = VisibilityMode::Micropolygon;
            o.shadingRate = rate;
            o.specularFilter = SpecularFilter::PerSample;
            const deep::FlatImage reyes = deep::flatten(renderDeep(ball, o));
            const float* r = reyes.plane(reyes.findChannel("R"));
            double energy = 0, worst = 0;
            for (std::size_t i = 0; i < reyes.pixelCount(); ++i)
                energy += r[i], worst = std::max(worst, double(std::abs(r[i] - rr[i])));
            std::printf("seed %u rate %g: energy %.4f of the ray render's, worst pixel %.4f\n",
                        seed, rate, energy / rayEnergy, worst);
            EXPECT_NEAR(energy / rayEnergy, 1.0, 0.01) << seed << " " << rate;
            // The peak pixel (9 to 24 here) differs by float rounding of the hit point that
            // the lobe's steepness (alpha 0.0064) turns into up to 0.5%.
            EXPECT_LT(worst, 0.02 * peak) << seed << " " << rate;
        }
    }
}

TEST(Render, RayAndMicropolygonModesAgree) {
    const Scene scene = sampleScene(160, 90);
    const deep::FlatImage ray = deep::flatten(renderDeep(scene, optionsFor(VisibilityMode::Ray)));
    const deep::FlatImage reyes =
        deep::flatten(renderDeep(scene, optionsFor(VisibilityMode::Micropolygon)));
    double sum = 0, worst = 0;
    std::size_t n = 0;
    for (int c = 0; c < ray.channelCount(); ++c)
        for (std::size_t i = 0; i < ray.pixelCount(); ++i, ++n) {
            if (ray.channelNames()[std::size_t(c)] == "Z") continue;
            const double d = std::abs(ray.plane(c)[i] - reyes.plane(c)[i]);
            sum += d, worst = std::max(worst, d);
        }
    std::printf("ray vs reyes: mean %.3g max %.3g\n", sum / n, worst);
    // Measured (docs/renderer.md): mean 2e-4, max 0.05 at silhouettes (micropolygon facets).
    EXPECT_LT(sum / n, 1e-3);
    EXPECT_LT(worst, 0.15);
}

TEST(Render, OutputDoesNotDependOnThreadsOrTiles) {
    const Scene scene = sampleScene(64, 36);
    for (VisibilityMode mode : {VisibilityMode::Ray, VisibilityMode::Micropolygon}) {
        RenderOptions one = optionsFor(mode), many = optionsFor(mode);
        one.threads = 1;
        many.threads = 2;
        many.tileSize = 7;
        const deep::DeepImage a = renderDeep(scene, one), b = renderDeep(scene, many);
        EXPECT_TRUE(samePixels(a, b, a.dataWindow())) << int(mode);
    }
}

// Through a lens, reyes walks each tile's rays by lens cell, four at a time: tiles of 7 pixels
// give other runs of rays (and partial last groups) than the default tiles, the same pixels.
TEST(Render, LensOutputDoesNotDependOnTiles) {
    Scene scene =
        loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/defocus_focus_near.json");
    scene.camera.width = 64, scene.camera.height = 36;
    RenderOptions one = optionsFor(VisibilityMode::Micropolygon), many = one;
    one.threads = 1;
    many.threads = 2;
    many.tileSize = 7;
    const deep::DeepImage a = renderDeep(scene, one), b = renderDeep(scene, many);
    EXPECT_GT(a.sampleCount(), 0u);
    EXPECT_TRUE(samePixels(a, b, a.dataWindow()));
}

TEST(Render, CropEqualsTheSameRegionOfTheFrame) {
    const Scene scene = sampleScene(64, 36);
    for (VisibilityMode mode : {VisibilityMode::Ray, VisibilityMode::Micropolygon}) {
        RenderOptions full = optionsFor(mode), crop = optionsFor(mode);
        crop.crop = deep::Box2i(Imath::V2i(13, 5), Imath::V2i(40, 30));
        const deep::DeepImage a = renderDeep(scene, full), b = renderDeep(scene, crop);
        EXPECT_EQ(b.dataWindow(), *crop.crop);
        EXPECT_EQ(b.displayWindow(), a.dataWindow());
        EXPECT_TRUE(samePixels(a, b, *crop.crop)) << int(mode);
    }
}

TEST(Render, CropOutsideTheFrameIsAnError) {
    const Scene scene = sampleScene(64, 36);
    RenderOptions o;
    o.crop = deep::Box2i(Imath::V2i(0, 0), Imath::V2i(64, 10));
    EXPECT_THROW(renderDeep(scene, o), deep::Error);
}

TEST(Render, AovChannelsCarryIdNormalAndPosition) {
    const Scene scene = parseScene("{" + camera90(4, 4) + R"(, "objects": [
        {"type": "quad", "id": 42, "size": [20, 20], "transform": {"translate": [0, 0, -2]}}]})",
                                   "t.json");
    RenderOptions o;
    o.aovs = parseAovs("id,N,P");
    const deep::DeepImage image = renderDeep(scene, o);
    const int id = image.findChannel("id"), nz = image.findChannel("N.z"),
              pz = image.findChannel("P.z");
    ASSERT_GE(id, 0);
    ASSERT_GE(nz, 0);
    ASSERT_GE(pz, 0);
    EXPECT_EQ(image.channels()[std::size_t(id)].type, deep::ChannelType::Uint);
    const std::size_t s = image.samples(1, 2).begin;
    EXPECT_EQ(image.uintData(id)[s], 42u);
    EXPECT_NEAR(std::abs(image.channelData(nz)[s]), 1.0f, 1e-6);
    EXPECT_NEAR(image.channelData(pz)[s], -2.0f, 1e-5);
}

// One pixel of fog, its left half lit by a red light, its right half by a blue one (a wall in the
// plane X = 0, edge-on to the camera, shadows each light from the other half). The default
// collapse averages the colour: one full-mask sample. With a colour tolerance the two lights keep
// apart: two samples of complementary masks, the left one red.
TEST(Render, ColorToleranceKeepsTwoLightsOfAFogPixelApart) {
    const Scene scene = parseScene(R"({
      "camera": {"resolution": [1, 1], "fov": 2, "position": [0, 0, 0], "look_at": [0, 0, -1]},
      "lights": [
        {"type": "point", "position": [-20, 0, -5], "intensity": 8000, "color": [1, 0, 0]},
        {"type": "point", "position": [20, 0, -5], "intensity": 8000, "color": [0, 0, 1]}],
      "objects": [{"type": "quad", "size": [40, 40],
                   "transform": {"rotate": [0, 90, 0], "translate": [0, 0, -5]}}],
      "media": [{"type": "box", "size": [4, 4, 2], "transform": {"translate": [0, 0, -5]},
                 "scattering": 0.5, "absorption": 0.05}]})",
                                   "t.json");
    // The samples of the fog's thick middle bin (the thin bins at its two faces carry almost no
    // light, both colours within the tolerance there).
    auto middle = [](const deep::DeepImage& image) {
        std::vector<std::size_t> out;
        const deep::SampleRange r = image.samples(0, 0);
        for (std::size_t i = r.begin; i < r.end(); ++i)
            if (image.zBack()[i] - image.zFront()[i] > 1.0f) out.push_back(i);
        return out;
    };
    RenderOptions o;
    o.collapse.colorTolerance = 0.05f; // the rays of one half spread by about 0.01
    const deep::DeepImage apart = renderDeep(scene, o);
    EXPECT_EQ(apart.sampleCount(0, 0), 4u);
    const std::vector<std::size_t> two = middle(apart);
    ASSERT_EQ(two.size(), 2u);
    const deep::Mask m0 = apart.masks()[two[0]], m1 = apart.masks()[two[1]];
    EXPECT_EQ(m0 & m1, 0u);
    EXPECT_EQ(m0 | m1, deep::kMaskFull);
    ASSERT_TRUE(m0 == deep::kMaskLeftHalf || m1 == deep::kMaskLeftHalf) << std::hex << m0;
    const std::size_t left = m0 == deep::kMaskLeftHalf ? two[0] : two[1];
    const std::size_t right = left == two[0] ? two[1] : two[0];
    const int r = apart.findChannel("R"), b = apart.findChannel("B");
    ASSERT_GE(r, 0);
    ASSERT_GE(b, 0);
    EXPECT_GT(apart.channelData(r)[left], 0.2f);
    EXPECT_EQ(apart.channelData(b)[left], 0.0f);
    EXPECT_GT(apart.channelData(b)[right], 0.2f);
    EXPECT_EQ(apart.channelData(r)[right], 0.0f);

    const deep::DeepImage averaged = renderDeep(scene, {});
    EXPECT_EQ(averaged.sampleCount(0, 0), 3u);
    const std::vector<std::size_t> one = middle(averaged);
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(averaged.masks()[one[0]], deep::kMaskFull);
    EXPECT_GT(averaged.channelData(r)[one[0]], 0.1f);
    EXPECT_GT(averaged.channelData(b)[one[0]], 0.1f);
}

TEST(Render, BadMeshIsAClearError) {
    const std::string dir = ::testing::TempDir();
    const std::string obj = dir + "/bad.obj";
    FILE* f = std::fopen(obj.c_str(), "w");
    std::fputs("v 0 0 0\nv 1 0 0\nf 1 2 9\n", f);
    std::fclose(f);
    const Scene scene =
        parseScene(R"({"objects": [{"name": "m", "type": "mesh", "file": ")" + obj + R"("}]})",
                   dir + "/s.json");
    try {
        renderDeep(scene, {});
        FAIL() << "expected an error";
    } catch (const deep::Error& e) {
        EXPECT_NE(std::string(e.what()).find("object \"m\""), std::string::npos) << e.what();
    }
}

} // namespace
} // namespace render
