// LookupImage::lookupClamped (lookup(u, v, false), the volume quadrature's inline lookup) against
// the wrapping lookup inside the image, where it needs no wrap, and at the clamped edges.
#include "lights.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace render {
namespace {

const std::string kGobo = std::string(DEEP_SOURCE_DIR) + "/samples/textures/gobo.png";

TEST(LookupImage, ClampedLookupIsTheClampingLookup) {
    const LookupImage image(kGobo);
    ASSERT_EQ(image.width(), 256);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> coord(-0.25f, 1.25f); // the edges' clamping too
    float worst = 0;
    int varied = 0;
    for (int i = 0; i < 100000; ++i) {
        const float u = coord(rng), v = coord(rng);
        // Clamped to the outer texels' centres: the same texels through the wrapping path.
        const float uc = std::clamp(u, 0.5f / 256, 1 - 0.5f / 256);
        const float vc = std::clamp(v, 0.5f / image.height(), 1 - 0.5f / image.height());
        const glm::vec3 a = image.lookupClamped(u, v), b = image.lookup(uc, vc, true);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a[c] - b[c]));
        varied += a.x != image.lookupClamped(0.5f, 0.5f).x;
    }
    EXPECT_LE(worst, 1e-6f);
    EXPECT_GT(varied, 1000); // the gobo's two colours were both met
    // A texel centre gives the texel; a non-finite coordinate gives black, as lookup does.
    const glm::vec3 centre = image.lookupClamped(10.5f / 256, 20.5f / 256);
    EXPECT_EQ(centre, image.lookup(10.5f / 256, 20.5f / 256, true));
    EXPECT_EQ(image.lookupClamped(NAN, 0.5f), glm::vec3(0));
    EXPECT_EQ(image.lookupClamped(0.5f, INFINITY), glm::vec3(0));
}

} // namespace
} // namespace render
