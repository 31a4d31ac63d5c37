// MediumRegion's translated boxes (the integrator's chord towards a light, a node at a time, takes
// o + shift instead of the inverse transform's product): the same bits as the product.
#include "volume_geometry.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <random>

namespace render {
namespace {

Medium box(const glm::dmat4& transform) {
    Medium m;
    m.shape = ShapeKind::Box;
    m.size = glm::dvec3(9, 4.5, 7);
    m.transform = transform;
    return m;
}

// The slab test on the product with the inverse transform, as intersect() computes it for any
// affine map.
bool reference(const glm::dmat4& transform, const glm::vec3& half, const glm::vec3& o,
               const glm::vec3& d, float& tIn, float& tOut) {
    const glm::mat4 inv = glm::mat4(glm::inverse(transform)); // as MediumRegion takes it
    const glm::vec3 po = glm::vec3(inv * glm::vec4(o, 1.0f));
    const glm::vec3 pd = glm::vec3(inv * glm::vec4(d, 0.0f));
    float lo = -HUGE_VALF, hi = HUGE_VALF;
    for (int k = 0; k < 3; ++k) {
        if (pd[k] == 0) {
            if (std::abs(po[k]) > half[k]) return false;
            continue;
        }
        const float r = 1.0f / pd[k];
        float a = (-half[k] - po[k]) * r, b = (half[k] - po[k]) * r;
        if (a > b) std::swap(a, b);
        lo = std::max(lo, a), hi = std::min(hi, b);
    }
    if (!(hi > lo)) return false;
    tIn = lo, tOut = hi;
    return true;
}

TEST(MediumRegion, ATranslatedBoxGivesTheProductsBits) {
    const glm::dmat4 t = glm::translate(glm::dmat4(1), glm::dvec3(0.3, 2.25, -0.7));
    const MediumRegion region(box(t));
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-6, 6);
    int hits = 0;
    for (int i = 0; i < 20000; ++i) {
        const glm::vec3 o(u(rng), u(rng), u(rng));
        glm::vec3 d(u(rng), u(rng), u(rng));
        if (i % 7 == 0) d.x = 0; // a zero component: the parallel-slab branch
        if (i % 11 == 0) d.z = -0.0f;
        float a = 0, b = 0, ra = 0, rb = 0;
        const bool got = region.intersect(o, d, a, b);
        ASSERT_EQ(got, reference(t, glm::vec3(4.5f, 2.25f, 3.5f), o, d, ra, rb)) << i;
        if (!got) continue;
        ++hits;
        ASSERT_EQ(a, ra) << i;
        ASSERT_EQ(b, rb) << i;
        // the chord from a point inside towards a "light" at distance 5
        const glm::vec3 p = o + d * (0.5f * (a + b));
        const glm::vec3 dir = glm::normalize(d);
        float ca = 0, cb = 0;
        ASSERT_TRUE(reference(t, glm::vec3(4.5f, 2.25f, 3.5f), p, dir, ca, cb));
        const float want = std::min(cb, 5.0f) - std::max(ca, 0.0f);
        EXPECT_EQ(region.chord(p, dir, 5.0f), want > 0 ? want : 0.0f) << i;
    }
    EXPECT_GT(hits, 2000); // most of the cases reached the comparison
}

TEST(MediumRegion, ARotatedBoxStillTakesTheProduct) {
    // 90 degrees about y: the box's 9 x 7 footprint turns, so a ray along x sees its 7 side.
    const glm::dmat4 r = glm::rotate(glm::dmat4(1), glm::radians(90.0), glm::dvec3(0, 1, 0));
    const MediumRegion region(box(r));
    float a = 0, b = 0;
    ASSERT_TRUE(region.intersect(glm::vec3(-10, 0, 0), glm::vec3(1, 0, 0), a, b));
    EXPECT_NEAR(b - a, 7.0f, 1e-5f);
    EXPECT_NEAR(a, 6.5f, 1e-5f);
}

} // namespace
} // namespace render
