// The defocus of a sharp vertical edge, column by column, against the thin lens's exact blur:
// the share of the disk of confusion on the lit side, averaged over the output pixel.
#include <deep/defocus.h>
#include <deep/flatten.h>

#include "deep_builder.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace deep;
using deeptest::makeImage;
using deeptest::S;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Share of a disk of radius r centred at 0 that lies at x < d (closed form).
double diskShareLeft(double d, double r) {
    if (d <= -r) return 0;
    if (d >= r) return 1;
    return 0.5 + (d * std::sqrt(r * r - d * d) + r * r * std::asin(d / r)) / (kPi * r * r);
}

// The thin lens's image of a unit step lit at x < edge, blurred by a disk of radius r, averaged
// over pixel column x (dense midpoint rule: 4,000 disk centres across the pixel).
double blurredEdge(int x, double edge, double r) {
    const int n = 4000;
    double s = 0;
    for (int i = 0; i < n; ++i) s += diskShareLeft(edge - (x + (i + 0.5) / n), r);
    return s / n;
}

// The fog validation's lens (85 mm at f/1.4 on 36 mm, focused at 4) over 160 pixels: the far
// gobo spot at 7.5 has a CoC of 1.34 px.
DefocusCamera farSpotCamera() {
    DefocusCamera c;
    c.focalLengthMm = 85;
    c.fStop = 1.4;
    c.filmbackWidthMm = 36;
    c.focusDistance = 4;
    c.imageWidthPx = 160;
    return c;
}

// A 50 mm lens on a 36 mm filmback over `width` pixels focused at 10 with the f-stop that gives
// a CoC of `radiusPx` at depth 4.
DefocusCamera cameraWithCoc(int width, double radiusPx) {
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.filmbackWidthMm = 36;
    c.imageWidthPx = width;
    c.focusDistance = 10;
    c.fStop = 50e-3 * (1.0 / 4 - 1.0 / 10) * (width * 50.0 / 36.0) / (2.0 * radiusPx);
    return c;
}

} // namespace

TEST(DefocusEdge, SurfaceEdgeFollowsTheDiskIntegral) {
    // An opaque card at depth 4 covering columns 0 to 19 and, in column 20, the first `sub`
    // subpixel columns (the edge at 20 + sub / 8). The rows repeat beyond the border, so every
    // row is the edge's profile. What is left is the lattice's: a footprint of s cells (s = 8
    // CoC) rasterised at cell centres; measured at most 0.0041 of the step (at 0.5 px).
    const int w = 40, h = 10, e = 20;
    for (int sub : {0, 3})
        for (double r : {0.5, 0.8, 1.0, 1.3, 1.34, 1.7, 2.0, 3.0}) {
            Mask part = 0;
            for (int row = 0; row < 8; ++row)
                for (int c = 0; c < sub; ++c) part |= Mask(1) << (row * 8 + c);
            std::vector<std::vector<S>> px(std::size_t(w * h));
            for (int y = 0; y < h; ++y)
                for (int x = 0; x <= e; ++x)
                    if (x < e || sub)
                        px[std::size_t(y * w + x)] = {
                            {4, 4, 1, 1, 1, 1, x < e ? Mask(0) : part, kFlagHardSurface}};
            const FlatImage f = defocusFlat(makeImage(w, h, px), cameraWithCoc(w, r));
            for (int x = e - 6; x <= e + 6; ++x)
                EXPECT_NEAR(f.at(f.findChannel("R"), x, h / 2), blurredEdge(x, e + sub / 8.0, r),
                            0.005)
                    << "CoC " << r << " px, edge at " << e << " + " << sub << "/8, column " << x;
        }
}

TEST(DefocusEdge, LightInsideASliceIsBlurredWhereItIs) {
    // Haze from 6.2 to 8.35 (CoC 1.03 to 1.49 px: one slice of blur, 1 to 1.5 px) in three
    // samples a pixel, light only in the middle one (6.9 to 8.1, CoC 1.21 to 1.45 px) and only
    // left of column 20: the far gobo spot's shaft and one of its cells' edges. The slices merge
    // a pixel's three samples into one piece (6.2 to 8.35). Blurred by the CoC of that range's
    // middle depth (7.275: 1.29 px) the edge was too sharp, by up to 0.0050 of the step per
    // column; by the mean CoC of the piece's light it is within 0.0014 (the lattice's error, as
    // above). The truth: the edge blurred by the CoC of each depth of the light (64 depths,
    // uniform in depth for this thin haze), seen through the front sample's alpha.
    const int w = 40, h = 10, e = 20;
    const float a = 1e-4f;
    const float z0 = 6.2f, z1 = 6.9f, z2 = 8.1f, z3 = 8.35f;
    std::vector<std::vector<S>> px(std::size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            px[std::size_t(y * w + x)] = {{z0, z1, 0, 0, 0, a, 0, kFlagsNone},
                                          {z1, z2, x < e ? 1.0f : 0.0f, 0, 0, a, 0, kFlagsNone},
                                          {z2, z3, 0, 0, 0, a, 0, kFlagsNone}};
    const DefocusCamera cam = farSpotCamera();
    ASSERT_GT(cam.cocScalePixels(z0), 1.0);
    ASSERT_LT(cam.cocScalePixels(z3), 1.5);
    DefocusStats stats;
    const FlatImage f = defocusFlat(makeImage(w, h, px), cam, {}, {}, &stats);
    EXPECT_EQ(stats.volumePieces, std::uint64_t(w * h)); // one piece a pixel: merged
    for (int x = e - 5; x <= e + 5; ++x) {
        double want = 0;
        const int nz = 64;
        for (int i = 0; i < nz; ++i)
            want += blurredEdge(x, e, cam.cocRadiusPixels(z1 + (z2 - z1) * (i + 0.5) / nz)) / nz;
        want *= 1.0 - a;
        const double got = f.at(f.findChannel("R"), x, h / 2);
        EXPECT_NEAR(got, want, 0.0025) << "column " << x;
    }
}
