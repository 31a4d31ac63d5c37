#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/sample_split.h>

#include "deep_builder.h"

#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <utility>

using namespace deep;
using deeptest::makeImage;
using deeptest::S;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr Mask kOneSubpixel = Mask(1) << (3 * 8 + 4); // sx 4, sy 3

// A 50 mm lens on a 36 mm filmback over `width` pixels focused at `focus`, with the f-stop that
// gives a circle of confusion of `radiusPx` pixels at `depth`.
DefocusCamera cameraFor(int width, double focus, double depth, double radiusPx) {
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.filmbackWidthMm = 36;
    c.imageWidthPx = width;
    c.focusDistance = focus;
    const double ppu = width * 50.0 / 36.0;
    c.fStop = 50e-3 * std::abs(1.0 / focus - 1.0 / depth) * ppu / (2.0 * radiusPx);
    return c;
}

// Every covered output subpixel in absolute subpixel coordinates (x right, y down), with the
// samples' R values, for an image of one layer.
std::vector<std::pair<int, int>> coveredSubpixels(const DeepImage& img,
                                                  std::vector<float>* values = nullptr) {
    std::vector<std::pair<int, int>> out;
    const int R = img.findChannel("R");
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
            const SampleRange r = img.samples(x, y);
            for (std::size_t s = r.begin; s < r.end(); ++s) {
                const Mask m = effectiveMask(img.masks()[s]);
                for (int b = 0; b < 64; ++b)
                    if ((m >> b) & 1u) {
                        out.push_back({8 * x + b % 8, 8 * y + 7 - b / 8});
                        if (values) values->push_back(img.channelData(R)[s]);
                    }
            }
        }
    return out;
}

// Lattice points with dx^2 + dy^2 <= R^2, counted independently of the library.
long latticeDisk(double R) {
    long n = 0;
    const long m = long(std::floor(R * R)), h = long(std::floor(R)) + 1;
    for (long dy = -h; dy <= h; ++dy)
        for (long dx = -h; dx <= h; ++dx) n += dx * dx + dy * dy <= m;
    return n;
}

double sumChannel(const FlatImage& f, const char* name) {
    const int c = f.findChannel(name);
    double s = 0;
    for (std::size_t i = 0; i < f.pixelCount(); ++i) s += f.plane(c)[i];
    return s;
}

// One sample in pixel (px, py) of a w x h image.
DeepImage onePoint(int w, int h, int px, int py, S s) {
    std::vector<std::vector<S>> pixels(std::size_t(w * h));
    pixels[std::size_t(py * w + px)] = {s};
    return makeImage(w, h, pixels);
}

} // namespace

TEST(DefocusCamera, CircleOfConfusionIsTheRenderersThinLens) {
    // The renderer: radius = f / (2 N) in metres, hfov = 2 atan(filmback / 2f) and
    // pixelsPerUnit = width / (2 tan(hfov / 2)), r = radius * |1/F - 1/z| * pixelsPerUnit.
    DefocusCamera c;
    c.focalLengthMm = 50;
    c.fStop = 1.0;
    c.focusDistance = 6;
    c.filmbackWidthMm = 36;
    c.imageWidthPx = 320;
    for (double z : {0.5, 1.2, 3.0, 6.0, 10.0, 1e6}) {
        const double hfov = 2.0 * std::atan(36.0 / (2.0 * 50.0));
        const double ppu = 320.0 / (2.0 * std::tan(hfov / 2.0));
        const double expected = 50e-3 / 2.0 * std::abs(1.0 / 6.0 - 1.0 / z) * ppu;
        EXPECT_NEAR(c.cocRadiusPixels(z), expected, 1e-12 * (1 + expected)) << z;
    }
    EXPECT_NEAR(c.cocRadiusPixels(1.2), 0.025 * (1 / 1.2 - 1 / 6.0) * 320 * 50 / 36.0, 1e-12);
    EXPECT_NEAR(c.cocRadiusPixels(1.2), 7.4074074, 1e-6);
    EXPECT_LT(c.cocScalePixels(1.2), 0.0); // in front of the focus plane: inverted
    EXPECT_GT(c.cocScalePixels(10.0), 0.0);
    EXPECT_EQ(c.cocScalePixels(6.0), 0.0);
    EXPECT_NEAR(c.cocScalePixels(INFINITY), 0.025 / 6.0 * 320 * 50 / 36.0, 1e-12);
    EXPECT_EQ(c.cocScalePixels(-1.0), 0.0);
    EXPECT_EQ(c.cocScalePixels(NAN), 0.0);
    // Scene units of centimetres: the lens radius is 100 times as many units.
    c.sceneUnitMetres = 0.01;
    EXPECT_NEAR(c.lensRadius(), 2.5, 1e-12);
}

TEST(DefocusCamera, ValuesFromTheHeader) {
    Imf::Header h;
    h.insert("focus", Imf::FloatAttribute(6.5f));
    h.insert("aperture", Imf::FloatAttribute(2.0f));
    h.insert("nominalFocalLength", Imf::FloatAttribute(35.0f));
    h.insert("sensorOverallDimensions", Imf::V2fAttribute(Imath::V2f(24.9f, 18.7f)));
    std::vector<std::string> used;
    DefocusCamera d;
    d.sceneUnitMetres = 0.5;
    const DefocusCamera c = defocusCameraFromHeader(h, d, &used);
    EXPECT_DOUBLE_EQ(c.focusDistance, 13.0); // metres over metres per unit
    EXPECT_DOUBLE_EQ(c.fStop, 2.0);
    EXPECT_DOUBLE_EQ(c.focalLengthMm, 35.0);
    EXPECT_FLOAT_EQ(float(c.filmbackWidthMm), 24.9f);
    EXPECT_EQ(used.size(), 4u);
    // Absent or non-positive values keep the defaults.
    Imf::Header e;
    e.insert("aperture", Imf::FloatAttribute(-1.0f));
    const DefocusCamera k = defocusCameraFromHeader(e, d);
    EXPECT_EQ(k.fStop, d.fStop);
    EXPECT_EQ(k.focusDistance, d.focusDistance);
}

TEST(DefocusCamera, BadValuesAreErrors) {
    DefocusCamera c;
    c.imageWidthPx = 10;
    EXPECT_NO_THROW(c.validate());
    c.fStop = 0;
    EXPECT_THROW(c.validate(), Error);
    c.fStop = 2;
    c.aperture.blades = 2;
    EXPECT_THROW(c.validate(), Error);
    const DeepImage img = onePoint(4, 4, 1, 1, {1, 1, 1, 1, 1, 1});
    DefocusOptions o;
    o.quality = 3;
    EXPECT_THROW(defocus(img, cameraFor(4, 5, 2, 1), o), Error);
}

TEST(Defocus, InFocusPointStaysAPoint) {
    for (auto method : {DefocusMethod::Scatter, DefocusMethod::Gather}) {
        DefocusOptions o;
        o.method = method;
        // Exactly on the focus plane, and blurred by a thousandth of a subpixel or less.
        for (float depth : {5.0f, 5.00002f}) {
            const DefocusCamera cam = cameraFor(9, 5.0, 4.0, 3.0);
            ASSERT_LT(8 * cam.cocRadiusPixels(depth), 1e-3);
            const DeepImage img = onePoint(
                9, 9, 4, 4, {depth, depth, 0.7f, 0.2f, 0.1f, 0.8f, kOneSubpixel, kFlagHardSurface});
            DefocusStats st;
            const DeepImage out = defocus(img, cam, o, &st);
            EXPECT_EQ(st.inFocusSamples, 1u);
            ASSERT_EQ(out.sampleCount(), 1u);
            ASSERT_EQ(out.sampleCount(4, 4), 1u);
            const std::size_t s = out.samples(4, 4).begin;
            EXPECT_EQ(out.masks()[s], kOneSubpixel);
            EXPECT_EQ(out.flags()[s], kFlagHardSurface);
            EXPECT_EQ(out.zFront()[s], depth);
            EXPECT_EQ(out.channelData(out.findChannel("R"))[s], 0.7f);
            EXPECT_EQ(out.channelData(out.findChannel("A"))[s], 0.8f);
        }
    }
    // A fifth of a subpixel of blur: the footprints blend continuously from the point (1 - t of
    // it stays, t goes to the 5 subpixels within one subpixel), so nothing jumps near focus.
    const DefocusCamera cam = cameraFor(9, 5.0, 4.0, 3.0);
    const float depth = 5.01f;
    const double t = 8 * cam.cocRadiusPixels(depth);
    ASSERT_GT(t, 0.1);
    ASSERT_LT(t, 0.3);
    DefocusOptions exact;
    exact.valueTolerance = 0;
    const DeepImage out = defocus(
        onePoint(9, 9, 4, 4, {depth, depth, 0.5f, 0, 0, 0.5f, kOneSubpixel, kFlagHardSurface}), cam,
        exact);
    std::vector<float> values;
    const auto covered = coveredSubpixels(out, &values);
    ASSERT_EQ(covered.size(), 5u);
    for (std::size_t i = 0; i < covered.size(); ++i) {
        const bool centre = covered[i] == std::make_pair(8 * 4 + 4, 8 * 4 + 7 - 3);
        EXPECT_NEAR(values[i], 0.5 * ((centre ? 1 - t : 0) + t / 5), 1e-6);
    }
}

TEST(Defocus, OutOfFocusPointSpreadsOverTheAnalyticDiskWithItsEnergy) {
    const float c = 0.6f, a = 0.9f;
    const double radius = 24.5 / 8; // 24.5 subpixels: half way between the disks of 24 and 25
    const DefocusCamera cam = cameraFor(16, 10.0, 4.0, radius);
    const double R8 = 8 * cam.cocRadiusPixels(4.0);
    ASSERT_NEAR(R8, 24.5, 1e-9);
    // One subpixel: its footprint blends the lattice disks of radius 24 and 25 around it.
    const DeepImage img =
        onePoint(16, 16, 8, 8, {4, 4, c, 0, 0, a, kOneSubpixel, kFlagHardSurface});
    std::vector<float> values;
    DefocusOptions exact;
    exact.valueTolerance = 0;
    const DeepImage out = defocus(img, cam, exact);
    const auto covered = coveredSubpixels(out, &values);
    const long n24 = latticeDisk(24), n25 = latticeDisk(25);
    EXPECT_EQ(long(covered.size()), n25);
    const int cx = 8 * 8 + 4, cy = 8 * 8 + 7 - 3;
    std::set<std::pair<int, int>> unique(covered.begin(), covered.end());
    EXPECT_EQ(unique.size(), covered.size());
    double total = 0, inner = 0;
    for (std::size_t i = 0; i < covered.size(); ++i) {
        const double dx = covered[i].first - cx, dy = covered[i].second - cy;
        const bool in24 = dx * dx + dy * dy <= 24 * 24;
        EXPECT_LE(dx * dx + dy * dy, 25 * 25);
        EXPECT_NEAR(values[i], c * ((in24 ? 0.5 / n24 : 0) + 0.5 / n25), 1e-9) << dx << "," << dy;
        total += values[i];
        if (in24) inner = values[i];
    }
    // The area it covers at full strength is the analytic CoC's, pi (24.5 subpixels)^2.
    EXPECT_NEAR(total / inner, kPi * R8 * R8, 0.01 * kPi * R8 * R8);
    // Energy: the flattened pixels sum to c / 64 (one subpixel of c), alpha likewise.
    const FlatImage flat = flatten(out);
    EXPECT_NEAR(sumChannel(flat, "R"), c / 64.0, 1e-6);
    EXPECT_NEAR(sumChannel(flat, "A"), a / 64.0, 1e-6);

    // A whole-pixel point at every quality and with the gather preview: total energy c.
    const DeepImage whole = onePoint(16, 16, 8, 8, {4, 4, c, 0, 0, a, 0, kFlagHardSurface});
    for (int q : {1, 2, 4, 8})
        for (auto method : {DefocusMethod::Scatter, DefocusMethod::Gather}) {
            DefocusOptions o;
            o.quality = q;
            o.method = method;
            const FlatImage f = defocusFlat(whole, cam, o);
            EXPECT_NEAR(sumChannel(f, "R"), c, 1e-5) << q;
            EXPECT_NEAR(sumChannel(f, "A"), a, 1e-5) << q;
            // The blur covers about the CoC's area (plus the pixel's own extent).
            int lit = 0;
            for (std::size_t i = 0; i < f.pixelCount(); ++i)
                lit += f.plane(f.findChannel("A"))[i] > 0;
            EXPECT_GE(lit, int(kPi * radius * radius * 0.9)) << q;
            EXPECT_LE(lit, int(kPi * (radius + 1.5) * (radius + 1.5))) << q;
        }
}

TEST(Defocus, VolumesKeepTheirDepthExtent) {
    const DefocusCamera cam = cameraFor(12, 10.0, 5.0, 2.0);
    const DeepImage img = onePoint(12, 12, 6, 6, {4, 6, 0.3f, 0.3f, 0.3f, 0.5f, 0, kFlagsNone});
    // Not cut into slices of blur, every piece spans the sample's range.
    DefocusOptions whole;
    whole.volumeSlicePx = 0;
    const DeepImage out = defocus(img, cam, whole);
    ASSERT_GT(out.sampleCount(), 20u);
    for (std::size_t s = 0; s < out.sampleCount(); ++s) {
        EXPECT_EQ(out.zFront()[s], 4.0f);
        EXPECT_EQ(out.zBack()[s], 6.0f);
        EXPECT_EQ(out.flags()[s], kFlagsNone);
    }
    EXPECT_TRUE(out.hasZBack());
    // Cut (the CoC runs from 3 px at depth 4 to 1.33 px at 6: 4 slices of 0.5 px; by default
    // the slices beyond 1 px are 1 to 1.5, 1.5 to 2.25 and 2.25 to 3.375 px: 3), the pieces
    // stay volumes inside the range and together span it.
    DefocusOptions fixed;
    fixed.volumeSliceRatio = 0;
    DefocusStats stats;
    defocus(img, cam, fixed, &stats);
    EXPECT_EQ(stats.volumePieces, 4u);
    const DeepImage cut = defocus(img, cam, {}, &stats);
    EXPECT_EQ(stats.volumePieces, 3u);
    float front = INFINITY, back = -INFINITY;
    for (std::size_t s = 0; s < cut.sampleCount(); ++s) {
        EXPECT_GE(cut.zFront()[s], 4.0f);
        EXPECT_LE(cut.zBack()[s], 6.0f);
        EXPECT_LT(cut.zFront()[s], cut.zBack()[s]);
        EXPECT_EQ(cut.flags()[s], kFlagsNone);
        front = std::min(front, cut.zFront()[s]);
        back = std::max(back, cut.zBack()[s]);
    }
    EXPECT_EQ(front, 4.0f);
    EXPECT_EQ(back, 6.0f);
}

TEST(Defocus, OneSurfaceStaysOpaque) {
    // An opaque wall out of focus, flat or tilted (depth changing by 0.1% a pixel): its pieces
    // add up to the wall, not to a half-transparent pile of small alphas. Tilted, neighbouring
    // footprints differ by whole rim subpixels, so their shares tile the wall only to ~1e-3.
    const int w = 24, h = 24;
    for (double tilt : {0.0, 0.001}) {
        std::vector<std::vector<S>> px(std::size_t(w * h));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float z = float(8.0 * (1 + tilt * x));
                px[std::size_t(y * w + x)] = {{z, z, 0.2f, 0.4f, 0.6f, 1.0f, 0, kFlagHardSurface}};
            }
        const DeepImage wall = makeImage(w, h, px);
        const FlatImage f = defocusFlat(wall, cameraFor(w, 3.0, 8.0, 4.0));
        const double tol = tilt ? 1e-3 : 1e-5;
        // The flat wall up to its borders (beyond the data window the edge pixels repeat).
        const int m = tilt ? 6 : 0;
        for (int y = m; y < h - m; ++y)
            for (int x = m; x < w - m; ++x) {
                EXPECT_NEAR(f.at(f.findChannel("A"), x, y), 1.0, tol) << x << "," << y;
                EXPECT_NEAR(f.at(f.findChannel("B"), x, y), 0.6, 0.6 * tol) << x << "," << y;
            }
        // Without the extension a corner gets about a quarter of its disk.
        DefocusOptions o;
        o.extendBorders = false;
        const FlatImage g = defocusFlat(wall, cameraFor(w, 3.0, 8.0, 4.0), o);
        EXPECT_NEAR(g.at(g.findChannel("A"), 0, 0), 0.25 + 2 * 0.5 / (kPi * 4), 0.08);
        EXPECT_NEAR(g.at(g.findChannel("A"), 12, 12), 1.0, tol);
    }
}

namespace {

// Fraction of a disk of radius r centred at distance d from the centre of a disk of radius R
// that lies inside it (circle-circle intersection area over pi r^2).
double insideFraction(double R, double r, double d) {
    if (d >= R + r) return 0;
    if (d <= R - r) return 1;
    const double a = r * r * std::acos((d * d + r * r - R * R) / (2 * d * r)) +
                     R * R * std::acos((d * d + R * R - r * r) / (2 * d * R)) -
                     0.5 * std::sqrt((-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R));
    return a / (kPi * r * r);
}

} // namespace

TEST(Defocus, ForegroundEdgeRevealsHiddenBackground) {
    // A red disk (radius 6 px, depth 2) over a blue wall (depth 10) in focus; pixels under the
    // disk also hold the wall (hidden). The blurred edge must show the wall through it.
    const int w = 40, h = 40;
    const double cx = 20, cy = 20, R = 6, r = 3;
    auto build = [&](bool hidden) {
        std::vector<std::vector<S>> px(std::size_t(w * h));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                Mask m = 0;
                for (int b = 0; b < 64; ++b) {
                    const double sx = x + (b % 8 + 0.5) / 8, sy = y + 1 - (b / 8 + 0.5) / 8;
                    if ((sx - cx) * (sx - cx) + (sy - cy) * (sy - cy) <= R * R) m |= Mask(1) << b;
                }
                auto& p = px[std::size_t(y * w + x)];
                if (m) p.push_back({2, 2, 1, 0, 0, 1, m == kMaskFull ? 0 : m, kFlagHardSurface});
                if (hidden)
                    p.push_back({10, 10, 0, 0, 1, 1, 0, kFlagHardSurface});
                else if (m != kMaskFull)
                    p.push_back({10, 10, 0, 0, 1, 1, m ? ~m : 0, kFlagHardSurface});
            }
        return makeImage(w, h, px);
    };
    const DefocusCamera cam = cameraFor(w, 10.0, 2.0, r);
    const FlatImage deepResult = defocusFlat(build(true), cam);
    const FlatImage without = defocusFlat(build(false), cam);
    const int A = deepResult.findChannel("A"), Rc = deepResult.findChannel("R"),
              B = deepResult.findChannel("B");
    double worstHole = 0;
    for (int y = 5; y < h - 5; ++y)
        for (int x = 5; x < w - 5; ++x) {
            // With the hidden wall the image stays opaque; without it the edge has holes.
            EXPECT_NEAR(deepResult.at(A, x, y), 1.0, 1e-4) << x << "," << y;
            worstHole = std::max(worstHole, 1.0 - double(without.at(A, x, y)));
            // The red there is the share of the lens that sees the disk (analytic, at the
            // pixel centre; the pixel average differs by the curvature over one pixel).
            const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
            EXPECT_NEAR(deepResult.at(Rc, x, y), insideFraction(R, r, d), 0.03) << x << "," << y;
            EXPECT_NEAR(deepResult.at(Rc, x, y) + deepResult.at(B, x, y), 1.0, 1e-4);
        }
    EXPECT_GT(worstHole, 0.3); // what a flat image (nothing behind the disk) gives
    // Just inside the edge (1.5 px in): the hidden wall shows.
    EXPECT_GT(deepResult.at(B, 24, 19), 0.15);
}

TEST(Defocus, DiskAndPolygonApertureShapes) {
    // 8 r = 32.01 subpixels: the disk of 32 lattice units, and 1% of the next ring (left out
    // below by counting only subpixels with more than 5% of the largest value).
    const double radius = 32.01 / 8;
    const int R8 = 32;
    struct Case {
        int blades;
        double rotation;
        double depth; // 5 is behind the focus plane (3), 2 in front
    };
    for (const Case& k :
         {Case{0, 0, 5}, Case{6, 0, 5}, Case{4, 45, 5}, Case{3, 0, 5}, Case{3, 0, 2}}) {
        DefocusCamera cam = cameraFor(24, 3.0, k.depth, radius);
        cam.aperture.blades = k.blades;
        cam.aperture.rotationDegrees = k.rotation;
        const DeepImage img =
            onePoint(24, 24, 12, 12,
                     {float(k.depth), float(k.depth), 1, 1, 1, 1, kOneSubpixel, kFlagHardSurface});
        std::vector<float> values;
        DefocusOptions exact;
        exact.valueTolerance = 0; // else the dim values of one pixel share a sample
        const auto all = coveredSubpixels(defocus(img, cam, exact), &values);
        const float top = *std::max_element(values.begin(), values.end());
        std::vector<std::pair<int, int>> covered;
        for (std::size_t i = 0; i < all.size(); ++i)
            if (values[i] > 0.05f * top) covered.push_back(all[i]);
        const int cx = 8 * 12 + 4, cy = 8 * 12 + 7 - 3;
        int minX = 1 << 20, maxX = -minX, minY = minX, maxY = -minX;
        for (const auto& p : covered) {
            minX = std::min(minX, p.first - cx), maxX = std::max(maxX, p.first - cx);
            minY = std::min(minY, p.second - cy), maxY = std::max(maxY, p.second - cy);
        }
        const double n = double(covered.size());
        SCOPED_TRACE(testing::Message() << "blades " << k.blades << " rotation " << k.rotation
                                        << " depth " << k.depth);
        const double Rs = 8 * radius;
        if (k.blades == 0) {
            EXPECT_EQ(minX, -R8);
            EXPECT_EQ(maxX, R8);
            EXPECT_EQ(minY, -R8);
            EXPECT_EQ(maxY, R8);
            EXPECT_EQ(n, double(latticeDisk(R8)));
            EXPECT_NEAR(n, kPi * Rs * Rs, 0.01 * kPi * Rs * Rs);
        } else if (k.blades == 6) {
            // A vertex straight up and down, flat sides at +-cos 30.
            EXPECT_EQ(minY, -R8);
            EXPECT_EQ(maxY, R8);
            EXPECT_EQ(maxX, int(std::floor(Rs * std::cos(kPi / 6))));
            EXPECT_EQ(minX, -maxX);
            EXPECT_NEAR(n, 1.5 * std::sqrt(3.0) * Rs * Rs, 0.015 * 1.5 * std::sqrt(3.0) * Rs * Rs);
        } else if (k.blades == 4) {
            // Turned 45 degrees: an axis-aligned square of half side R / sqrt 2.
            const int half = int(std::floor(Rs / std::sqrt(2.0)));
            EXPECT_EQ(maxX, half);
            EXPECT_EQ(minX, -half);
            EXPECT_EQ(maxY, half);
            EXPECT_EQ(minY, -half);
            EXPECT_EQ(n, double((2 * half + 1) * (2 * half + 1)));
        } else if (k.depth > 3) {
            // Behind the focus plane: the triangle's vertex points up (y down: minY), flat side
            // at half the radius below.
            EXPECT_EQ(minY, -R8);
            EXPECT_EQ(maxY, R8 / 2);
            EXPECT_NEAR(n, 0.75 * std::sqrt(3.0) * Rs * Rs, 0.03 * 0.75 * std::sqrt(3.0) * Rs * Rs);
        } else {
            // In front of it the aperture's image is turned over.
            EXPECT_EQ(maxY, R8);
            EXPECT_EQ(minY, -R8 / 2);
        }
    }
}

namespace {

// A foreground of random opaque and translucent samples over a background, with masks.
DeepImage randomScene(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<std::vector<S>> px(std::size_t(w * h));
    for (auto& p : px) {
        const float zb = 9.0f + u(rng);
        p.push_back({zb, zb, u(rng), u(rng), u(rng), 1, 0, kFlagHardSurface});
        if (u(rng) < 0.4f) {
            const float z = 1.5f + u(rng);
            const Mask m = (Mask(rng()) << 32) | Mask(rng());
            p.push_back({z, z, 0.5f * u(rng), 0.5f * u(rng), 0.5f * u(rng), 0.5f + 0.5f * u(rng), m,
                         kFlagHardSurface});
        }
        if (u(rng) < 0.1f) p.push_back({4, 6, 0.1f, 0.1f, 0.1f, 0.2f, 0, kFlagsNone});
    }
    return makeImage(w, h, px);
}

} // namespace

TEST(Defocus, IdenticalForAnyThreadCount) {
    const DeepImage img = randomScene(48, 32, 7);
    DefocusCamera cam = cameraFor(48, 5.0, 2.0, 3.5);
    cam.aperture.blades = 5;
    cam.aperture.rotationDegrees = 10;
    for (int q : {8, 2}) {
        DefocusOptions o;
        o.quality = q;
        o.threads = 1;
        const DeepImage a = defocus(img, cam, o);
        o.threads = 2;
        const DeepImage b = defocus(img, cam, o);
        ASSERT_EQ(a.sampleCounts(), b.sampleCounts());
        const std::size_t n = a.sampleCount();
        ASSERT_GT(n, img.sampleCount());
        EXPECT_EQ(std::memcmp(a.zFront(), b.zFront(), n * 4), 0);
        EXPECT_EQ(std::memcmp(a.zBack(), b.zBack(), n * 4), 0);
        EXPECT_EQ(std::memcmp(a.masks(), b.masks(), n * 8), 0);
        for (int c = 0; c < a.channelCount(); ++c)
            EXPECT_EQ(std::memcmp(a.channelData(c), b.channelData(c), n * 4), 0);
        EXPECT_EQ(a.state(), DeepState::Sorted);
    }
}

TEST(Defocus, EnergyIsConservedAwayFromTheBorder) {
    // Translucent foreground pieces over nothing: no occlusion, so the flattened sum of a
    // defocused image equals the input's (nothing falls off a large enough frame).
    const int w = 40, h = 40;
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<std::vector<S>> px(std::size_t(w * h));
    double total = 0;
    for (int y = 15; y < 25; ++y)
        for (int x = 15; x < 25; ++x) {
            const Mask m = (Mask(rng()) << 32) | Mask(rng());
            const float r = 0.05f * u(rng);
            px[std::size_t(y * w + x)] = {{2, 2, r, 0, 0, 0.05f, m, kFlagHardSurface}};
            total += r * bitCount(m) / 64.0;
        }
    const DeepImage img = makeImage(w, h, px);
    for (int blades : {0, 7})
        for (int q : {1, 2, 4, 8}) {
            DefocusCamera cam = cameraFor(w, 6.0, 2.0, 5.0);
            cam.aperture.blades = blades;
            DefocusOptions o;
            o.quality = q;
            o.valueTolerance = 0;
            const FlatImage f = defocusFlat(img, cam, o);
            // Pieces of one pinhole layer at one depth sum, their alphas stay small: exact.
            EXPECT_NEAR(sumChannel(f, "R"), total, 1e-4 * total) << blades << " q" << q;
        }
}

TEST(Defocus, MaxRadiusClampsTheBlur) {
    const DeepImage img = onePoint(32, 32, 16, 16, {2, 2, 1, 1, 1, 1, 0, kFlagHardSurface});
    DefocusOptions o;
    o.maxRadiusPx = 2;
    DefocusStats st;
    const auto covered = coveredSubpixels(defocus(img, cameraFor(32, 6.0, 2.0, 10.0), o, &st));
    EXPECT_EQ(st.clampedSamples, 1u);
    EXPECT_NEAR(st.maxCocPx, 10.0, 1e-6);
    for (const auto& p : covered) {
        EXPECT_LE(std::abs(p.first / 8 - 16), 3);
        EXPECT_LE(std::abs(p.second / 8 - 16), 3);
    }
}

namespace {

// A fog slab from depth 3 to 12 (alpha 0.6, same everywhere) over a grey wall at 12.5, split in
// depth differently in neighbouring columns as a renderer's volume segments are (one sample, two
// or three contiguous ones with the same composite, by the log law): its flattened image is
// uniform, and so must be its defocus.
constexpr double kSlabFront = 3, kSlabBack = 12;

// The slab's parts between consecutive `cuts` (kSlabFront to kSlabBack, alpha 0.6, colour 0.3,
// 0.2, 0.1 premultiplied), by the log law, over a grey wall at 12.5.
std::vector<S> slabOverWall(const std::vector<double>& cuts) {
    const double alpha = 0.6, colour[3] = {0.3, 0.2, 0.1};
    std::vector<S> samples;
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
        const SplitAlpha p = splitSample(alpha, false, kSlabFront, kSlabBack, cuts[i], cuts[i + 1]);
        samples.push_back({float(cuts[i]), float(cuts[i + 1]), float(colour[0] * p.colorFactor),
                           float(colour[1] * p.colorFactor), float(colour[2] * p.colorFactor),
                           float(p.alpha), 0, kFlagsNone});
    }
    samples.push_back({12.5f, 12.5f, 0.5f, 0.5f, 0.5f, 1.0f, 0, kFlagHardSurface});
    return samples;
}

DeepImage splitFogSlab(int w, int h) {
    const double zf = kSlabFront, zb = kSlabBack;
    std::vector<std::vector<S>> px(std::size_t(w * h));
    for (int x = 0; x < w; ++x) {
        std::vector<double> cuts = {zf};
        if (x % 3 == 1) cuts.push_back(5.0 + 0.05 * x);
        if (x % 3 == 2) {
            cuts.push_back(4.5 + 0.03 * x);
            cuts.push_back(7.0 + 0.02 * x);
        }
        cuts.push_back(zb);
        const std::vector<S> samples = slabOverWall(cuts);
        for (int y = 0; y < h; ++y) px[std::size_t(y * w + x)] = samples;
    }
    return makeImage(w, h, px);
}

// Largest step between neighbouring columns of row y over R, G, B and A.
double largestColumnJump(const FlatImage& f, int y) {
    double jump = 0;
    for (const char* name : {"R", "G", "B", "A"}) {
        const int c = f.findChannel(name);
        for (int x = 0; x + 1 < f.width(); ++x)
            jump = std::max(jump, double(std::abs(f.at(c, x + 1, y) - f.at(c, x, y))));
    }
    return jump;
}

} // namespace

TEST(Defocus, SplitFogSlabAcrossTheFocusHasNoSeam) {
    // Focus at 6, inside the slab: its CoC runs from 3 px in front to about 3 px behind. The
    // exact answer is the uniform input, so what is left is float rounding of the split samples
    // and of the layer sums (about 1e-7 a value): 1e-5 is the noise bound. Without the volume
    // slices, pieces of one and of three samples a pixel add up as one layer next to each
    // other and the columns jump by a few percent.
    const int w = 30, h = 6;
    const DeepImage fog = splitFogSlab(w, h);
    const DefocusCamera cam = cameraFor(w, 6.0, 3.0, 3.0);
    const FlatImage pinhole = flatten(fog);
    ASSERT_LT(largestColumnJump(pinhole, 3), 1e-6);
    const FlatImage dof = defocusFlat(fog, cam);
    EXPECT_LT(largestColumnJump(dof, 3), 1e-5);
    for (const char* name : {"R", "A"})
        EXPECT_NEAR(dof.at(dof.findChannel(name), 10, 3),
                    pinhole.at(pinhole.findChannel(name), 10, 3), 1e-5)
            << name;
    DefocusOptions unsliced;
    unsliced.volumeSlicePx = 0;
    EXPECT_GT(largestColumnJump(defocusFlat(fog, cam, unsliced), 3), 0.01);
}

TEST(Defocus, AdaptiveSlicesKeepAStronglyBlurredFogSlabUniform) {
    // The slab of the seam test through a lens 4 times as wide: 12 px of CoC in front, 6 px
    // behind. Slices that grow with the CoC (the default, half of it beyond 1 px, and a quarter
    // beyond 2 px) still cut every column's samples on one grid, so the uniform slab stays
    // uniform within float rounding, with fewer pieces than the fixed 0.5 px steps.
    const int w = 60, h = 6;
    const DeepImage fog = splitFogSlab(w, h);
    const DefocusCamera cam = cameraFor(w, 6.0, 3.0, 12.0);
    const FlatImage pinhole = flatten(fog);
    DefocusOptions fixed;
    fixed.volumeSliceRatio = 0;
    DefocusStats sf;
    const FlatImage fine = defocusFlat(fog, cam, fixed, {}, &sf);
    EXPECT_LT(largestColumnJump(fine, 3), 1e-5);
    // 0.5 px steps: 24 slices in front of the focus and 12 behind (36). A quarter of the CoC
    // beyond 2 px: 4 + 9 in front, 4 + 5 behind (22 / 36 = 0.61); half of it beyond 1 px: 2 + 7
    // and 2 + 5 (16 / 36 = 0.44).
    const std::pair<float, double> cases[] = {{0.25f, 22.0 / 36}, {0.5f, 16.0 / 36}};
    for (const auto& [ratio, share] : cases) {
        DefocusOptions adaptive;
        adaptive.volumeSliceRatio = ratio;
        DefocusStats sa;
        const FlatImage dof = defocusFlat(fog, cam, adaptive, {}, &sa);
        EXPECT_LT(largestColumnJump(dof, 3), 1e-5) << ratio;
        for (const char* name : {"R", "G", "B", "A"})
            for (int x : {5, 30, 54})
                EXPECT_NEAR(dof.at(dof.findChannel(name), x, 3),
                            pinhole.at(pinhole.findChannel(name), x, 3), 1e-5)
                    << name << " " << x << " " << ratio;
        EXPECT_NEAR(double(sa.volumePieces) / double(sf.volumePieces), share, 0.04) << ratio;
    }
}

TEST(Defocus, OverlappingVolumesOfOnePixelAreNotAddedUp) {
    // Every pixel holds two half-transparent volumes that overlap in depth and an opaque wall
    // behind. A blur of a uniform image is the image itself, so the interior must keep its
    // pixels: the two volumes composite as they overlap (alpha 0.75 in front of the wall), they
    // are not summed into one layer (alpha 1, the wall hidden).
    const int w = 16, h = 16;
    const std::vector<S> pixel = {
        {2, 4, 0, 0, 0.25f, 0.5f}, {3, 5, 0.25f, 0, 0, 0.5f}, {10, 10, 0, 1, 0, 1}};
    const DeepImage img = makeImage(w, h, std::vector<std::vector<S>>(std::size_t(w * h), pixel));
    const FlatImage pinhole = flatten(img);
    const FlatImage dof = defocusFlat(img, cameraFor(w, 1.0, 10.0, 1.5));
    for (const char* name : {"R", "G", "B", "A"})
        EXPECT_NEAR(dof.at(dof.findChannel(name), 8, 8),
                    pinhole.at(pinhole.findChannel(name), 8, 8), 1e-4)
            << name;
}

TEST(Defocus, AStackDoesNotSpanAnotherSampleOfItsPixel) {
    // A point at 1 and a wall at 100 move alike through a lens focused far away and would be
    // stacked into one sample from 1 to 100; a volume from 0.5 to 2 around the point lies in
    // that gap, so they stay apart and the pixel keeps its flatten.
    const DeepImage img = deeptest::makePixel({{1, 1, 0.5f, 0, 0, 0.5f, 0, kFlagHardSurface},
                                               {100, 100, 0, 0.5f, 0, 1, 0, kFlagHardSurface},
                                               {0.5f, 2, 0, 0, 0.2f, 0.5f}});
    DefocusCamera cam = cameraFor(1, 1e6, 1.0, 1e-5); // far below a subpixel everywhere
    DefocusStats stats;
    const FlatImage dof = defocusFlat(img, cam, {}, {}, &stats);
    EXPECT_EQ(stats.lockedSamples, 0u);
    const FlatImage pinhole = flatten(img);
    for (const char* name : {"R", "G", "B", "A"})
        EXPECT_NEAR(dof.at(dof.findChannel(name), 0, 0),
                    pinhole.at(pinhole.findChannel(name), 0, 0), 1e-6)
            << name;
}

TEST(Defocus, LightInFrontOfASurfaceDoesNotMergeBehindIt) {
    // Every pixel: lit haze from 8.5 to 9, dark haze from 9 to 10.05 and a blue wall at 10 that
    // the last haze sample runs past (as the renderer's depth grid gives it), all in one slice
    // of blur (1.5 to 2.25 px). A blur of a uniform image is the image itself. Merged into one
    // piece from 8.5 to 10.05, the lit haze's light spread over the whole range by the log law
    // and 3% of it went behind the wall: R 1.6e-3 low. Pieces do not merge across the front of
    // a surface of their pixel.
    const int w = 12, h = 12;
    const std::vector<S> pixel = {{8.5f, 9.0f, 0.05f, 0, 0, 0.02f},
                                  {9.0f, 10.05f, 0, 0, 0, 0.05f},
                                  {10, 10, 0, 0, 0.3f, 1, 0, kFlagHardSurface}};
    const DeepImage img = makeImage(w, h, std::vector<std::vector<S>>(std::size_t(w * h), pixel));
    const DefocusCamera cam = cameraFor(w, 4.0, 7.5, 1.34);
    ASSERT_GT(cam.cocScalePixels(8.5), 1.5);
    ASSERT_LT(cam.cocScalePixels(10.05), 2.25);
    const FlatImage pinhole = flatten(img);
    const FlatImage dof = defocusFlat(img, cam);
    for (const char* name : {"R", "G", "B", "A"})
        EXPECT_NEAR(dof.at(dof.findChannel(name), 6, 6),
                    pinhole.at(pinhole.findChannel(name), 6, 6), 1e-5)
            << name;
}

namespace {

// A haze from 3 to 12 (alpha 0.6, colour premultiplied 0.3, 0.2, 0.1) over a grey wall at 12.5,
// the same in every pixel: as one thick sample (n = 1) or as about n consecutive samples cut at
// the depths 3 (12 / 3)^((i + o) / n), each its part by the log law (the renderer's
// --volume-depth-ratio cuts); o = 0, or with `stagger` a third of a step more in each column of
// three (x % 3 / 3), so that neighbouring columns' samples overlap in depth.
DeepImage uniformHaze(int w, int h, int n, bool stagger = false) {
    const double zf = kSlabFront, zb = kSlabBack;
    std::vector<std::vector<S>> px(std::size_t(w * h));
    for (int x = 0; x < w; ++x) {
        const double o = stagger ? (x % 3) / 3.0 : 0.0;
        std::vector<double> cuts = {zf};
        for (int i = 1; i <= n; ++i) {
            const double z = zf * std::pow(zb / zf, (i - 1 + o) / n);
            if (z > cuts.back() && z < zb) cuts.push_back(z);
        }
        cuts.push_back(zb);
        const std::vector<S> samples = slabOverWall(cuts);
        for (int y = 0; y < h; ++y) px[std::size_t(y * w + x)] = samples;
    }
    return makeImage(w, h, px);
}

// Largest difference over R, G, B and A between two images in row y, columns [x0, x1].
double largestDifference(const FlatImage& a, const FlatImage& b, int y, int x0, int x1) {
    double d = 0;
    for (const char* name : {"R", "G", "B", "A"})
        for (int x = x0; x <= x1; ++x)
            d = std::max(d, double(std::abs(a.at(a.findChannel(name), x, y) -
                                            b.at(b.findChannel(name), x, y))));
    return d;
}

} // namespace

TEST(Defocus, UnslicedHazeOfManyThinSamplesKeepsItsColour) {
    // A blur of a uniform image is the image itself, whatever number of samples the haze is cut
    // into. Without slices every sample is scattered with its own CoC (1.6 to 2.9 px here):
    // neighbouring pixels' pieces over the same depths add up side by side, and a pixel's
    // samples one behind the other composite, however many there are. Float rounding of the
    // layer sums is about 1e-7 a value; 1e-5 is the bound. Added up in one layer instead (alpha
    // summed, capped at 1), the 32 samples gave B 0.088 low (the haze 1.44 times too bright,
    // the wall seen through 0.14 instead of 0.40), and 2 samples 2e-3 (far samples of pixels
    // whose near ones do not reach the output pixel added beside those near ones).
    const int w = 24, h = 8;
    const DefocusCamera cam = cameraFor(w, 2.0, 12.0, 2.9);
    DefocusOptions unsliced;
    unsliced.volumeSlicePx = 0;
    for (int n : {1, 2, 4, 5, 32}) {
        const DeepImage haze = uniformHaze(w, h, n);
        const FlatImage pinhole = flatten(haze);
        for (const DefocusOptions& o : {unsliced, DefocusOptions{}})
            EXPECT_LT(largestDifference(defocusFlat(haze, cam, o), pinhole, 4, 4, 19), 1e-5)
                << n << " samples, slice " << o.volumeSlicePx;
    }
}

TEST(Defocus, UnslicedHazeCutDifferentlyInNeighbouringColumnsKeepsItsColour) {
    // The haze of the test above, its cuts a third of a step apart in neighbouring columns:
    // their samples overlap in depth and share one run of layers, more than four of a pixel, so
    // a pixel's fifth sample begins a new run (summed into the fourth layer: 0.044 off with 8
    // samples, 0.090 with 32). What is left is each thick sample's one CoC (about 2/n of the
    // CoC range in depth a sample): measured 2.7e-4 with 8 samples, 2e-5 with 32.
    const int w = 24, h = 8;
    const DefocusCamera cam = cameraFor(w, 2.0, 12.0, 2.9);
    DefocusOptions unsliced;
    unsliced.volumeSlicePx = 0;
    const std::pair<int, double> cases[] = {{8, 1e-3}, {32, 1e-4}};
    for (const auto& [n, bound] : cases) {
        const DeepImage haze = uniformHaze(w, h, n, true);
        const FlatImage pinhole = flatten(haze);
        EXPECT_LT(largestDifference(defocusFlat(haze, cam, unsliced), pinhole, 4, 4, 19), bound)
            << n;
        EXPECT_LT(largestDifference(defocusFlat(haze, cam), pinhole, 4, 4, 19), 1e-5) << n;
    }
}
