// The stacks step of defocus() (defocus_stacks.h): samples of one pixel with nearly the same blur
// are composited before scattering; what comes out must still add up with the neighbours.
#include <deep/defocus.h>
#include <deep/flatten.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

using namespace deep;
using deeptest::box;
using deeptest::channel;
using deeptest::TestSample;

namespace {

constexpr int kW = 16, kH = 4, kSeam = 8;
constexpr float kColourA[3] = {0.2f, 0.4f, 0.6f}, kColourB[3] = {0.7f, 0.5f, 0.3f};

std::vector<Channel> rgbaId() {
    return {channel("R"), channel("G"), channel("B"), channel("A"),
            channel("id", ChannelType::Uint)};
}

TestSample opaque(int x, int y, float z, Mask mask, const float* c, unsigned id) {
    return {x, y, z, z, mask, kFlagHardSurface, {c[0], c[1], c[2], 1.0, double(id)}};
}

// Two opaque surfaces that meet inside pixel kSeam of every row, as a deep render keeps them (every
// surface along a subpixel's ray, hidden or not): A (id 1, depth za) covers the columns left of the
// seam and the seam pixel's left half; B (id 2, depth zb > za) covers every pixel. `crossing`: A
// goes on behind B (depth zb + (zb - za)) in the seam pixel's right half, as a floor does that
// passes under a wall; else B lies behind A wherever A is.
DeepImage seam(float za, float zb, bool crossing) {
    std::vector<TestSample> s;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (x < kSeam) s.push_back(opaque(x, y, za, kMaskFull, kColourA, 1));
            if (x == kSeam) s.push_back(opaque(x, y, za, kMaskLeftHalf, kColourA, 1));
            s.push_back(opaque(x, y, zb, kMaskFull, kColourB, 2));
            if (crossing && x == kSeam)
                s.push_back(opaque(x, y, 2 * zb - za, ~kMaskLeftHalf, kColourA, 1));
        }
    return deeptest::buildImage(box(0, 0, kW - 1, kH - 1), rgbaId(), s);
}

// What moving together means: the pixels' pinhole composite as one surface at depth z, blurred.
DeepImage composite(float z) {
    std::vector<TestSample> s;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (x < kSeam) s.push_back(opaque(x, y, z, kMaskFull, kColourA, 0));
            if (x == kSeam) {
                s.push_back(opaque(x, y, z, kMaskLeftHalf, kColourA, 0));
                s.push_back(opaque(x, y, z, ~kMaskLeftHalf, kColourB, 0));
            }
            if (x > kSeam) s.push_back(opaque(x, y, z, kMaskFull, kColourB, 0));
        }
    return deeptest::buildImage(box(0, 0, kW - 1, kH - 1), rgbaId(), s);
}

// A 50 mm lens on a 36 mm filmback focused at `focus`, with a CoC of `radiusPx` at `depth`.
DefocusCamera lens(double focus, double depth, double radiusPx) {
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.filmbackWidthMm = 36;
    c.imageWidthPx = kW;
    c.focusDistance = focus;
    c.fStop = 50e-3 * std::abs(1.0 / focus - 1.0 / depth) * (kW * 50.0 / 36.0) / (2.0 * radiusPx);
    return c;
}

double largestAlphaDeficit(const FlatImage& f) {
    const int a = f.findChannel("A");
    double deficit = 0;
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x)
            deficit = std::max(deficit, 1.0 - double(f.at(a, x, y)));
    return deficit;
}

// Largest difference in R, G, B of row 1 between two flat images.
double largestColourDifference(const FlatImage& f, const FlatImage& g) {
    double d = 0;
    for (const char* name : {"R", "G", "B"})
        for (int x = 0; x < kW; ++x)
            d = std::max(d, double(std::abs(f.at(f.findChannel(name), x, 1) -
                                            g.at(g.findChannel(name), x, 1))));
    return d;
}

} // namespace

TEST(DefocusStacks, OpaqueSeamOfTwoSurfacesWithTheSameBlurHasNoHole) {
    // A in front of the focus and B behind it, 0.8% apart, with circles of confusion of the same
    // radius (0.45 px; signed scales -0.45 and +0.45, within the stack tolerance): the same
    // footprints, so
    // the defocus of this opaque scene must be opaque up to float rounding of the pieces' sums
    // (about 1e-7 a value), and its colour the blurred composite. Stacks at the seam composite A
    // over B; when the composite's pieces of A and of B went to two layers (their own ids), they
    // composited over each other where they overlap instead of adding up: alpha down to 0.87.
    const double za = 9.96, zb = 10.04, focus = 2.0 / (1.0 / za + 1.0 / zb);
    const DefocusCamera cam = lens(focus, za, 0.45);
    ASSERT_NEAR(cam.cocScalePixels(zb), -cam.cocScalePixels(za), 1e-9);
    for (bool crossing : {false, true}) {
        DefocusStats stats;
        const FlatImage f = flatten(defocus(seam(float(za), float(zb), crossing), cam, {}, &stats));
        EXPECT_GT(stats.lockedSamples, 0u) << crossing;
        EXPECT_LT(largestAlphaDeficit(f), 1e-6) << crossing;
        EXPECT_LT(largestColourDifference(f, flatten(defocus(composite(float(za)), cam))), 1e-5)
            << crossing;
    }
}

TEST(DefocusStacks, OpaqueSeamOfTwoSurfacesWithNearlyEqualBlurHasNoHole) {
    // Depths 10 and 10.02 (CoC 2.5 px and 0.3% more): what is left of the alpha is the footprints'
    // difference in radius where A's and B's pieces meet (2.2e-4 measured; a tilted wall leaves
    // 1e-3, Defocus.OneSurfaceStaysOpaque), against 0.24 with the composite's pieces in two layers.
    const DefocusCamera cam = lens(3.0, 10.0, 2.5);
    for (bool crossing : {false, true}) {
        DefocusStats stats;
        const FlatImage f = flatten(defocus(seam(10.0f, 10.02f, crossing), cam, {}, &stats));
        EXPECT_GT(stats.lockedSamples, 0u) << crossing;
        EXPECT_LT(largestAlphaDeficit(f), 1e-3) << crossing;
        EXPECT_LT(largestColourDifference(f, flatten(defocus(composite(10.0f), cam))), 2e-3)
            << crossing;
    }
}

TEST(DefocusStacks, SeamIsTheSameForAnyThreadCount) {
    const DeepImage image = seam(10.0f, 10.02f, true);
    DefocusOptions one, four;
    one.threads = 1;
    four.threads = 4;
    const DeepImage a = defocus(image, lens(3.0, 10.0, 2.5), one);
    EXPECT_EQ(deeptest::bitDifference(a, defocus(image, lens(3.0, 10.0, 2.5), four)), "");
    // The rule is at work here: without stacks the result differs.
    DefocusOptions apart = one;
    apart.stackTolerancePx = 0;
    EXPECT_NE(deeptest::bitDifference(a, defocus(image, lens(3.0, 10.0, 2.5), apart)), "");
}

namespace {

// The crossing seam of seam() on a taller image (rows away from the top and bottom edges), A red
// at depth 10 and B green at 10.02, behind or inside a uniform absorbing slab (colour 0, alpha
// `slab`, full masks) from depth `front` to `back`: overlapping both surfaces, as a renderer's last
// fog sample of a pixel runs past the surfaces it ends on, or wholly in front. slab = 0: no slab.
constexpr int kTallH = 10;

DeepImage seamInSlab(double slab, float front, float back) {
    const float red[3] = {1, 0, 0}, green[3] = {0, 1, 0};
    const float za = 10.0f, zb = 10.02f;
    std::vector<TestSample> s;
    for (int y = 0; y < kTallH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (slab > 0) s.push_back({x, y, front, back, kMaskFull, 0, {0, 0, 0, slab, 3.0}});
            if (x < kSeam) s.push_back(opaque(x, y, za, kMaskFull, red, 1));
            if (x == kSeam) s.push_back(opaque(x, y, za, kMaskLeftHalf, red, 1));
            s.push_back(opaque(x, y, zb, kMaskFull, green, 2));
            if (x == kSeam) s.push_back(opaque(x, y, 2 * zb - za, ~kMaskLeftHalf, red, 1));
        }
    return deeptest::buildImage(box(0, 0, kW - 1, kTallH - 1), rgbaId(), s);
}

// Sum of channel `name` over the pixels at least 3 px from every edge.
double innerSum(const FlatImage& f, const char* name) {
    const int c = f.findChannel(name);
    double sum = 0;
    for (int y = 3; y < kTallH - 3; ++y)
        for (int x = 3; x < kW - 3; ++x) sum += double(f.at(c, x, y));
    return sum;
}

} // namespace

TEST(DefocusStacks, SeamInsideAnAbsorbingSlabKeepsItsLight) {
    // Two surfaces meeting inside a volume sample that overlaps both, or behind one: the light of
    // each that reaches the inner pixels must be the haze-free defocus's times the slab's
    // transmittance in front of it, (1 - alpha)^(fraction of the slab's thickness in front). The
    // stacks used to skip pixels whose volume had not ended where the surfaces begin, so each
    // surface was scattered whole, A's part hidden behind B included: R 2.1% over, G 4.1% short
    // with the overlapping slab. Measured with the rule: both within 3e-6 (the footprints'
    // difference in radius, as above).
    const DefocusCamera cam = lens(3.0, 10.0, 1.5);
    const double slab = 0.6;
    const FlatImage clear = flatten(defocus(seamInSlab(0, 0, 0), cam));
    for (const auto& [front, back] : {std::pair{9.95f, 10.09f}, std::pair{9.0f, 9.9f}}) {
        const FlatImage fogged = flatten(defocus(seamInSlab(slab, front, back), cam));
        auto transmittance = [&](double z) {
            const double inside = std::clamp((z - front) / double(back - front), 0.0, 1.0);
            return std::pow(1.0 - slab, inside);
        };
        const double r = innerSum(fogged, "R") / (innerSum(clear, "R") * transmittance(10.0));
        const double g = innerSum(fogged, "G") / (innerSum(clear, "G") * transmittance(10.02));
        EXPECT_NEAR(r, 1.0, 1e-4) << front;
        EXPECT_NEAR(g, 1.0, 1e-4) << front;
    }
}

namespace {

// A floor (A, red, id 1) meeting a surface standing on it (B, green, id 2) inside the seam pixel
// of every row, as the main job's floor meets the wall: left of the seam the floor alone, rising
// to depth 10; in the seam pixel the floor's front piece (left half, 10 to 10.002) and B (right
// half, 10.001 to 10.0025) overlap in depth with disjoint masks, the floor going on behind B
// (right half, from 10.003); right of the seam B with the floor behind it. With `glass`, a
// half-transparent sample in front of everything (that alpha at depth 0.5, far from the others'
// blur, full masks), as the main job's ring stands in front of the wall.
DeepImage floorMeetingASurface(double glass) {
    const float red[3] = {1, 0, 0}, green[3] = {0, 1, 0};
    auto thick = [](int x, int y, float zf, float zb, Mask m, const float* c, unsigned id) {
        return TestSample{x, y, zf, zb, m, kFlagHardSurface, {c[0], c[1], c[2], 1.0, double(id)}};
    };
    std::vector<TestSample> s;
    for (int y = 0; y < kTallH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (glass > 0)
                s.push_back({x, y, 0.5f, 0.5f, kMaskFull, kFlagHardSurface, {0, 0, 0, glass, 3.0}});
            if (x < kSeam) // rising towards the seam, 0.002 a pixel
                s.push_back(thick(x, y, 10.0f - 0.002f * float(kSeam - x),
                                  10.0f - 0.002f * float(kSeam - 1 - x), kMaskFull, red, 1));
            if (x == kSeam) {
                s.push_back(thick(x, y, 10.0f, 10.002f, kMaskLeftHalf, red, 1));
                s.push_back(thick(x, y, 10.001f, 10.0025f, ~kMaskLeftHalf, green, 2));
                s.push_back(thick(x, y, 10.003f, 10.005f, ~kMaskLeftHalf, red, 1));
            }
            if (x > kSeam) {
                s.push_back(thick(x, y, 10.001f, 10.0025f, kMaskFull, green, 2));
                s.push_back(thick(x, y, 10.02f, 10.025f, kMaskFull, red, 1));
            }
        }
    return deeptest::buildImage(box(0, 0, kW - 1, kTallH - 1), rgbaId(), s);
}

// What the pinhole sees of floorMeetingASurface() without the glass, as one surface at depth z.
DeepImage floorSeenAsOneSurface(float z) {
    const float red[3] = {1, 0, 0}, green[3] = {0, 1, 0};
    std::vector<TestSample> s;
    for (int y = 0; y < kTallH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (x <= kSeam)
                s.push_back(opaque(x, y, z, x < kSeam ? kMaskFull : kMaskLeftHalf, red, 0));
            if (x >= kSeam)
                s.push_back(opaque(x, y, z, x > kSeam ? kMaskFull : ~kMaskLeftHalf, green, 0));
        }
    return deeptest::buildImage(box(0, 0, kW - 1, kTallH - 1), rgbaId(), s);
}

// Largest alpha deficit over the pixels at least 3 px from every edge.
double innerAlphaDeficit(const FlatImage& f) {
    const int a = f.findChannel("A");
    double deficit = 0;
    for (int y = 3; y < kTallH - 3; ++y)
        for (int x = 3; x < kW - 3; ++x) deficit = std::max(deficit, 1.0 - double(f.at(a, x, y)));
    return deficit;
}

} // namespace

TEST(DefocusStacks, SurfaceOverlappingTheFloorInDepthLeavesNoHole) {
    // The floor's front piece in the seam pixel overlaps B in depth, so it is not strictly in
    // front of B; but no subpixel holds both. B and the floor behind it were stacked (a run of
    // two ids, whose pieces add up with the other surfaces') without the floor's front piece,
    // whose pieces then composited under B's instead of adding: alpha down to 0.765, light 4.3%
    // short (G 9.3%). Opaque in, opaque out (alpha within 1e-5), the light kept (R + G within
    // 1e-5 of the blurred pinhole composite); R and G each within 2e-3, measured -1.5e-3 and
    // +1.8e-3: where the floor's layer and B's overlap in depth, flattening mixes them.
    const DefocusCamera cam = lens(1.0, 10.0, 1.5);
    const FlatImage seen = flatten(defocus(floorSeenAsOneSurface(10.001f), cam));
    for (double glass : {0.0, 0.6}) {
        DefocusStats stats;
        const FlatImage f = flatten(defocus(floorMeetingASurface(glass), cam, {}, &stats));
        EXPECT_GT(stats.lockedSamples, 0u) << glass;
        EXPECT_LT(innerAlphaDeficit(f) / (1.0 - glass), 1e-5) << glass;
        const double r = innerSum(f, "R") / (1.0 - glass), g = innerSum(f, "G") / (1.0 - glass);
        const double r0 = innerSum(seen, "R"), g0 = innerSum(seen, "G");
        EXPECT_NEAR((r + g) / (r0 + g0), 1.0, 1e-5) << glass;
        EXPECT_NEAR(r / r0, 1.0, 2e-3) << glass;
        EXPECT_NEAR(g / g0, 1.0, 2e-3) << glass;
    }
}

namespace {

// The main job's wall standing on its floor, seen through the main job's lens (52.3 mm at f/2
// on a 36 mm filmback, 400 px wide, scene unit 0.1, focused at 6.2): rows above kLine hold the
// wall (B, green, id 2, depth 9.8) with the floor behind it (A, red, id 1); row kLine is
// where they meet, as a deep render gives it: B and the floor behind it in 63 subpixels, the
// floor reaching 0.1 deep, and in the 64th B again in front of a piece of floor, within the
// floor's depths; below, the floor alone, 0.1 nearer a row (its blur shrinks by 0.08 px a row).
constexpr int kWallW = 24, kWallH = 24, kLine = 11;

DeepImage wallOnTheFloor(double haze) {
    const float red[3] = {1, 0, 0}, green[3] = {0, 1, 0};
    auto thick = [](int x, int y, float zf, float zb, Mask m, const float* c, unsigned id) {
        return TestSample{x, y, zf, zb, m, kFlagHardSurface, {c[0], c[1], c[2], 1.0, double(id)}};
    };
    const Mask corner = 1, rest = ~corner;
    std::vector<TestSample> s;
    for (int y = 0; y < kWallH; ++y)
        for (int x = 0; x < kWallW; ++x) {
            if (haze > 0) s.push_back({x, y, 5.0f, 5.5f, kMaskFull, 0, {0, 0, 0, haze, 3.0}});
            if (y < kLine) {
                s.push_back(thick(x, y, 9.798f, 9.801f, kMaskFull, green, 2));
                s.push_back(thick(x, y, 9.9f, 10.0f, kMaskFull, red, 1));
            } else if (y == kLine) {
                s.push_back(thick(x, y, 9.798f, 9.801f, rest, green, 2));
                s.push_back(thick(x, y, 9.8011f, 9.9f, rest, red, 1));
                s.push_back(thick(x, y, 9.8013f, 9.8013f, corner, green, 2));
                s.push_back(thick(x, y, 9.805f, 9.805f, corner, red, 1));
            } else {
                const float z = 9.8f - 0.1f * float(y - kLine - 1);
                s.push_back(thick(x, y, z - 0.1f, z, kMaskFull, red, 1));
            }
        }
    return deeptest::buildImage(box(0, 0, kWallW - 1, kWallH - 1), rgbaId(), s);
}

} // namespace

TEST(DefocusStacks, WallFootOnTheFloorStaysOpaque) {
    // Above the line the wall's runs hold only the wall (the floor behind it hidden), so their
    // pieces must add up with the floor's; the floor's own pieces come from no run (nothing
    // hides it). The floor's layer, first in depth, began no group, so the wall's layer
    // composited under it: alpha down to 0.809 (with the haze, a volume layer first in depth,
    // the same). In row kLine B's corner piece overlaps the floor behind B in depth, with a
    // disjoint mask; that floor is hidden wholly by B, so the corner piece does not join B's run
    // and that floor is scattered whole (joined: 0.747). Measured with the rules: alpha 1 within
    // float rounding for 4 rows each side of the line.
    DefocusCamera cam;
    cam.focalLengthMm = 52.3;
    cam.filmbackWidthMm = 36;
    cam.fStop = 2;
    cam.focusDistance = 6.2;
    cam.imageWidthPx = 400;
    cam.sceneUnitMetres = 0.1;
    for (double haze : {0.0, 0.3}) {
        DefocusStats stats;
        const FlatImage f = flatten(defocus(wallOnTheFloor(haze), cam, {}, &stats));
        EXPECT_GT(stats.lockedSamples, 0u);
        const int a = f.findChannel("A");
        double deficit = 0;
        for (int y = kLine - 4; y <= kLine + 4; ++y)
            for (int x = 0; x < kWallW; ++x)
                deficit = std::max(deficit, 1.0 - double(f.at(a, x, y)));
        EXPECT_LT(deficit / (1.0 - haze), 1e-5) << haze;
    }
}
