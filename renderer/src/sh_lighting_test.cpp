// Spherical-harmonic environment lighting: the projection of a constant and of a cosine lobe
// against their analytic coefficients, the order-2 irradiance against the exact one (the
// truncation error of the clamped cosine), the lat-long path through an image file, and a diffuse
// plane under a constant environment rendered from SH against the map and the closed form.
#include "brdf.h"
#include "lights.h"
#include "render.h"
#include "sh_lighting.h"

#include <deep/deep_image.h>
#include <deep/flat_image.h>
#include <deep/flat_io.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace render {
namespace {

constexpr float kPi = 3.14159265358979f;

// L(d) = max(0, d.y): a cosine lobe about +Y (up in the lat-long mapping).
glm::vec3 upLobe(const glm::vec3& d) {
    return glm::vec3(std::max(0.0f, d.y));
}

// Its coefficients: Y00 * pi, Y1-1 * 2pi/3, Y20 * (-pi/4), Y22 * (-pi/4), the rest 0.
std::array<float, 9> upLobeCoefficients() {
    return {0.282095f * kPi,     0.488603f * 2 * kPi / 3, 0, 0, 0, 0, -0.315392f * kPi / 4, 0,
            -0.546274f * kPi / 4};
}

TEST(ShLighting, ConstantProjectsToBandZeroAndGivesItsRadianceBackExactly) {
    const glm::vec3 c(0.3f, 0.5f, 2.0f);
    const ShCoefficients sh = shOfConstant(c);
    for (int k = 1; k < 9; ++k) EXPECT_EQ(sh[std::size_t(k)], glm::vec3(0));
    for (const glm::vec3 n :
         {glm::vec3(0, 1, 0), glm::vec3(0, -1, 0), glm::normalize(glm::vec3(1, 2, -3))}) {
        const glm::vec3 d = shDiffuse(sh, n);
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(d[i], c[i], 1e-5f * c[i]);
    }
}

TEST(ShLighting, CosineLobeProjectsToItsAnalyticCoefficients) {
    const ShCoefficients sh = shOfLatLong(upLobe, 256, 128);
    const std::array<float, 9> expected = upLobeCoefficients();
    for (int k = 0; k < 9; ++k)
        EXPECT_NEAR(sh[std::size_t(k)].x, expected[std::size_t(k)], 2e-4f) << "coefficient " << k;
}

TEST(ShLighting, CosineLobeIrradianceIsExactUpToTheOrderTwoTruncation) {
    // Exact: (1/pi) * integral of max(0, y) max(0, n.d) = 2/3 at n = +Y, 0 at n = -Y. The order-2
    // sum gives 1/4 + 1/3 + 5/64 at +Y and 1/4 - 1/3 + 5/64 < 0 (clamped) at -Y: the truncation
    // error is 1/192 both ways.
    const ShCoefficients sh = shOfLatLong(upLobe, 256, 128);
    EXPECT_NEAR(shDiffuse(sh, glm::vec3(0, 1, 0)).x, 2.0f / 3 - 1.0f / 192, 2e-4f);
    EXPECT_EQ(shDiffuse(sh, glm::vec3(0, -1, 0)).x, 0.0f);
    // Sideways: exact 2 / (3 pi) = 0.2122, the order-2 sum 1/4 - 5/128 = 0.2109.
    const float side = shDiffuse(sh, glm::vec3(1, 0, 0)).x;
    EXPECT_NEAR(side, 0.25f - 5.0f / 128, 2e-4f);
    EXPECT_NEAR(side, 2 / (3 * kPi), 1.5e-3f);
}

TEST(ShLighting, LatLongImageProjectsThroughTheEnvironment) {
    // A one-channel lat-long file whose rows hold max(0, cos(theta)), read back as the scene's
    // environment at intensity 2.
    const int w = 128, h = 64;
    deep::FlatImage image(deep::Box2i({0, 0}, {w - 1, h - 1}), deep::Box2i({0, 0}, {w - 1, h - 1}),
                          {"Y"});
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            image.at(0, x, y) = std::max(0.0f, std::cos((y + 0.5f) * kPi / h));
    const std::string path = ::testing::TempDir() + "/sh_lobe.exr";
    deep::writeFlatImage(path, image);
    Scene scene;
    scene.environment.file = path;
    scene.environment.color = glm::dvec3(1);
    scene.environment.intensity = 2;
    LightSet lights(scene);
    lights.projectEnvironmentToSh();
    const std::array<float, 9> expected = upLobeCoefficients();
    for (int k = 0; k < 9; ++k)
        EXPECT_NEAR(lights.environmentSh()[std::size_t(k)].y, 2 * expected[std::size_t(k)], 1e-3f)
            << "coefficient " << k;
}

TEST(ShLighting, DiffusePlaneUnderAConstantEnvironmentGetsItsIrradiance) {
    // A grey dielectric quad facing the camera head on under a constant environment: the flat
    // render's pixel is the split-sum reflectance times the radiance, from SH as from the map.
    Scene scene;
    scene.camera.width = scene.camera.height = 4;
    scene.camera.horizontalFovDegrees = 10;
    Object quad;
    quad.shape.kind = ShapeKind::Quad;
    quad.shape.size = glm::dvec3(10, 10, 1);
    quad.material.color = glm::dvec3(0.5, 0.6, 0.7);
    quad.material.roughness = 0.7;
    scene.objects.push_back(quad);
    scene.environment.color = glm::dvec3(0.8, 1.0, 1.2);
    scene.environment.shDiffuse = true;
    RenderOptions options;
    options.samplesPerPixel = 1;
    const deep::FlatImage sh = renderFlat(scene, options);
    options.shading.environmentDiffuse = EnvironmentDiffuseMethod::Map;
    const deep::FlatImage map = renderFlat(scene, options);
    SurfaceParameters s;
    s.baseColor = glm::vec3(quad.material.color);
    s.roughness = 0.7f;
    const BrdfLobes r = environmentReflectance(s, 1.0f);
    for (int c = 0; c < 3; ++c) {
        const float expected = (r.diffuse[c] + r.specular[c]) * float(scene.environment.color[c]);
        EXPECT_NEAR(sh.at(c, 2, 2), expected, 2e-3f * expected) << c; // the pixel sees nv ~ 1
        EXPECT_NEAR(sh.at(c, 2, 2), map.at(c, 2, 2), 1e-5f) << c;
    }
}

} // namespace
} // namespace render
