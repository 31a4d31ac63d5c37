// samples/scenes/bleed_box.json: a red box in a white room lit by a spot, with instant radiosity
// on. In both visibility modes the right wall beside the box turns red with the bounce and stays
// grey without it; the `indirect` AOV is the beauty's difference on the same samples; the deep
// flatten equals the flat render; a farm tile has the whole frame's bits, with a directional light
// added too.
#include "render.h"
#include "scene_json.h"

#include <deep/flatten.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace render {
namespace {

constexpr int kWidth = 80, kHeight = 60;

Scene bleedScene() {
    Scene s = loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/bleed_box.json");
    s.camera.width = kWidth;
    s.camera.height = kHeight;
    s.indirect.vplPaths = 128;
    return s;
}

std::uint32_t idOf(const Scene& scene, const std::string& name) {
    for (const Object& o : scene.objects)
        if (o.name == name) return o.id;
    throw std::runtime_error("bleed_box.json has no object " + name);
}

// Pixels whose every sample is the right wall's.
std::vector<std::size_t> wallPixels(const deep::DeepImage& image, std::uint32_t wall) {
    const int idc = image.findChannel("id");
    std::vector<std::size_t> out;
    for (std::size_t p = 0; p < image.pixelCount(); ++p) {
        const deep::SampleRange r = image.samples(p);
        bool only = r.end() > r.begin;
        for (std::size_t i = r.begin; i < r.end(); ++i)
            only = only && image.uintData(idc)[i] == wall;
        if (only) out.push_back(p);
    }
    return out;
}

// Red over green of the flattened pixels, summed.
double redOverGreen(const deep::FlatImage& f, const std::vector<std::size_t>& pixels) {
    double r = 0, g = 0;
    for (std::size_t p : pixels)
        r += f.plane(f.findChannel("R"))[p], g += f.plane(f.findChannel("G"))[p];
    return r / g;
}

deep::FlatImage flattenOf(const deep::DeepImage& image) {
    deep::FlattenOptions fo;
    fo.channels = {"R", "G", "B", "A", "indirect.R", "indirect.G", "indirect.B"};
    fo.depth = false;
    return deep::flatten(image, fo);
}

class BleedBoxScene : public ::testing::TestWithParam<VisibilityMode> {};

TEST_P(BleedBoxScene, WallBesideTheBoxIsTintedOnlyWithIndirectLight) {
    const VisibilityMode mode = GetParam();
    const Scene scene = bleedScene();
    RenderOptions options;
    options.mode = mode;
    options.samplesPerPixel = 4;
    options.aovs = parseAovs("id,indirect");
    options.collapse = RenderOptions::exactCollapse();
    const deep::DeepImage on = renderDeep(scene, options);
    options.shading.indirect = IndirectMethod::Off;
    const deep::DeepImage off = renderDeep(scene, options);
    ASSERT_EQ(on.sampleCount(), off.sampleCount()); // the same samples, lit differently
    const std::vector<std::size_t> wall = wallPixels(on, idOf(scene, "right_wall"));
    ASSERT_GT(wall.size(), 50u);
    const deep::FlatImage a = flattenOf(on), b = flattenOf(off);
    const double tintOn = redOverGreen(a, wall), tintOff = redOverGreen(b, wall);
    std::printf("%s: right wall red/green %.3f with indirect light, %.4f without (%zu pixels)\n",
                mode == VisibilityMode::Ray ? "ray" : "reyes", tintOn, tintOff, wall.size());
    EXPECT_NEAR(tintOff, 1.0, 1e-4); // white wall, white light, grey environment
    EXPECT_GT(tintOn, 1.1);          // measured 1.15 in both modes
    // The indirect AOV is what the bounce adds to the beauty, sample by sample.
    double maxDiff = 0, indirectSum = 0;
    for (std::size_t p = 0; p < a.pixelCount(); ++p)
        for (int c = 0; c < 3; ++c) {
            const double added = double(a.plane(c)[p]) - double(b.plane(c)[p]);
            const double aov = a.plane(4 + c)[p];
            maxDiff =
                std::max(maxDiff, std::abs(added - aov) / std::max(1.0, double(a.plane(c)[p])));
            indirectSum += aov;
            EXPECT_EQ(b.plane(4 + c)[p], 0.0f);
        }
    EXPECT_GT(indirectSum, 0.0);
    EXPECT_LT(maxDiff, 1e-5);
}

TEST_P(BleedBoxScene, DeepFlattenEqualsTheFlatRender) {
    const VisibilityMode mode = GetParam();
    const Scene scene = bleedScene();
    RenderOptions options;
    options.mode = mode;
    options.samplesPerPixel = 4;
    const deep::FlatImage reference = renderFlat(scene, options);
    const deep::FlatImage deepFlat = deep::flatten(renderDeep(scene, options));
    RenderOptions exactOptions = options;
    exactOptions.collapse = RenderOptions::exactCollapse();
    const deep::FlatImage exact = deep::flatten(renderDeep(scene, exactOptions));
    for (int c = 0; c < 4; ++c) {
        const std::string name(1, "RGBA"[c]);
        double mean = 0, exactRelMax = 0, exactMean = 0;
        const float* pd = deepFlat.plane(deepFlat.findChannel(name));
        const float* pe = exact.plane(exact.findChannel(name));
        const float* pr = reference.plane(c);
        for (std::size_t i = 0; i < reference.pixelCount(); ++i) {
            const double scale = std::max(1.0, std::abs(double(pr[i])));
            mean += std::abs(double(pd[i]) - double(pr[i]));
            exactMean += std::abs(double(pe[i]) - double(pr[i]));
            exactRelMax = std::max(exactRelMax, std::abs(double(pe[i]) - double(pr[i])) / scale);
        }
        mean /= double(reference.pixelCount());
        exactMean /= double(reference.pixelCount());
        std::printf("  %c: deep flatten vs flat mean %.3g; exact collapse mean %.3g, max relative "
                    "%.3g\n",
                    "RGBA"[c], mean, exactMean, exactRelMax);
        if (mode == VisibilityMode::Ray) {
            // The reference's own hits shaded with the same VPLs: the exact collapse matches to
            // float rounding; the default one merges within 1% of depth and 0.01 of alpha
            // (docs/collapse.md; measured mean 1.2e-4).
            EXPECT_LT(exactRelMax, 2e-6) << c;
            EXPECT_LT(mean, 5e-4) << c;
        } else {
            // Shading at micropolygon vertices, interpolated, against ray tracing (measured mean
            // 1.4e-3 in red).
            EXPECT_LT(exactMean, 5e-3) << c;
            EXPECT_LT(mean, 5e-3) << c;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Render, BleedBoxScene,
                         ::testing::Values(VisibilityMode::Ray, VisibilityMode::Micropolygon),
                         [](const ::testing::TestParamInfo<VisibilityMode>& i) {
                             return i.param == VisibilityMode::Ray ? "Ray" : "Micropolygon";
                         });

TEST(BleedBoxTile, FarmTileHasTheWholeFramesBits) {
    // The VPL set depends on the scene and the seed alone, so a tile (here one of a 16-pixel farm
    // grid, and an unaligned crop) shades with the whole frame's VPLs, in both modes.
    const Scene scene = bleedScene();
    for (VisibilityMode mode : {VisibilityMode::Ray, VisibilityMode::Micropolygon}) {
        RenderOptions options;
        options.mode = mode;
        options.samplesPerPixel = 4;
        options.tileSize = 16;
        const deep::FlatImage whole = deep::flatten(renderDeep(scene, options));
        for (const deep::Box2i& crop :
             {deep::Box2i({32, 16}, {47, 31}), deep::Box2i({13, 5}, {40, 30})}) {
            options.crop = crop;
            const deep::FlatImage tile = deep::flatten(renderDeep(scene, options));
            for (int c = 0; c < 4; ++c)
                for (int y = crop.min.y; y <= crop.max.y; ++y)
                    for (int x = crop.min.x; x <= crop.max.x; ++x)
                        ASSERT_EQ(tile.at(c, x, y), whole.at(c, x, y))
                            << int(mode) << " channel " << c << " pixel " << x << "," << y;
        }
    }
}

TEST(BleedBoxTile, WithASunTheTileStillHasTheWholeFramesBits) {
    // A directional light through the open front: its VPLs start on the bounding sphere's disk,
    // which depends on the scene alone, so a crop still shades with the whole frame's set; and
    // they add bounced light (the indirect AOV's sum grows).
    Scene scene = bleedScene();
    RenderOptions options;
    options.samplesPerPixel = 4;
    options.tileSize = 16;
    options.aovs = parseAovs("indirect");
    auto indirectSum = [](const deep::FlatImage& f) {
        double sum = 0;
        for (std::size_t p = 0; p < f.pixelCount(); ++p) sum += f.plane(4)[p];
        return sum;
    };
    const double spotOnly = indirectSum(flattenOf(renderDeep(scene, options)));
    Light sun;
    sun.kind = LightKind::Directional;
    sun.direction = glm::normalize(glm::dvec3(0.2, -0.4, -1));
    sun.intensity = 3;
    scene.lights.push_back(sun);
    const deep::FlatImage whole = flattenOf(renderDeep(scene, options));
    std::printf("indirect light with the sun over the spot's alone: %.3f\n",
                indirectSum(whole) / spotOnly);
    EXPECT_GT(indirectSum(whole), 2 * spotOnly); // measured 3.04
    const deep::Box2i crop({13, 5}, {40, 30});
    options.crop = crop;
    const deep::FlatImage tile = flattenOf(renderDeep(scene, options));
    for (int c = 0; c < 7; ++c)
        for (int y = crop.min.y; y <= crop.max.y; ++y)
            for (int x = crop.min.x; x <= crop.max.x; ++x)
                ASSERT_EQ(tile.at(c, x, y), whole.at(c, x, y))
                    << "channel " << c << " pixel " << x << "," << y;
}

} // namespace
} // namespace render
