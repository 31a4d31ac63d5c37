// The lens term the micropolygon mode's per-sample check uses (lensShiftPixels) is project()'s:
// a point seen through lens point L lands at its pinhole position plus (Lx, -Ly) times it.
#include "camera_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace render {
namespace {

TEST(CameraModel, LensShiftIsProjectsLensTerm) {
    Camera c;
    c.width = 320, c.height = 180;
    c.position = glm::dvec3(0.5, 1, 6);
    c.lookAt = glm::dvec3(0, 0.5, 0);
    c.apertureRadius = 0.2;
    c.focusDepth = 5;
    const CameraModel cam(c);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    float worst = 0, largest = 0;
    for (int i = 0; i < 2000; ++i) {
        const glm::vec3 p(3 * u(rng), 2 * u(rng), 4 * u(rng)); // depths 2 to 10
        const float lx = u(rng), ly = u(rng);
        const glm::vec3 pin = cam.project(p, 0, 0), lens = cam.project(p, lx, ly);
        const float shift = cam.lensShiftPixels(pin.z);
        worst = std::max(
            {worst, std::abs(pin.x + lx * shift - lens.x), std::abs(pin.y - ly * shift - lens.y)});
        largest = std::max(largest, std::abs(shift));
    }
    EXPECT_LT(worst, 1e-3f);  // the check's margin is 0.01 pixels
    EXPECT_GT(largest, 5.0f); // the lens moves points by pixels here (not trivially 0)
    // A pinhole does not move them.
    c.apertureRadius = 0;
    EXPECT_EQ(CameraModel(c).lensShiftPixels(3.0f), 0.0f);
}

TEST(CameraModel, AtLensIsProjectBitForBit) {
    Camera c;
    c.width = 320, c.height = 180;
    c.position = glm::dvec3(0.5, 1, 6);
    c.lookAt = glm::dvec3(0, 0.5, 0);
    c.apertureRadius = 0.2;
    c.focusDepth = 5;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (const double aperture : {0.2, 0.0}) {
        c.apertureRadius = aperture;
        const CameraModel cam(c);
        int moved = 0;
        for (int i = 0; i < 2000; ++i) {
            const glm::vec3 p(3 * u(rng), 2 * u(rng), 4 * u(rng));
            const float lx = u(rng), ly = u(rng);
            const glm::vec3 want = cam.project(p, lx, ly);
            const CameraModel::LensPoint q = cam.lensPoint(p);
            const glm::vec3 got = cam.atLens(q, lx, ly);
            EXPECT_EQ(got.x, want.x);
            EXPECT_EQ(got.y, want.y);
            EXPECT_EQ(got.z, want.z);
            moved += got.x != cam.atLens(q, 0, 0).x;
        }
        EXPECT_EQ(moved > 1900, aperture > 0); // the lens point matters only with a lens
    }
}

} // namespace
} // namespace render
