// Defocus of volume samples whose masks differ inside a pixel (a renderer's collapse that keeps a
// pixel's rays apart where their light differs: deeprender --color-tolerance).
#include <deep/defocus.h>
#include <deep/flatten.h>
#include <deep/sample_split.h>

#include "deep_builder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace deep;
using deeptest::makeImage;
using deeptest::S;

namespace {

constexpr Mask kLeft = 0x0F0F0F0F0F0F0F0FULL; // columns 0 to 3 of every subpixel row
constexpr Mask kTop = 0xFFFFFFFF00000000ULL;  // subpixel rows 4 to 7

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

// A haze from zf to zb (alpha 0.6 over the whole range, the same density everywhere) cut into n
// cells at the depths zf (zb / zf)^(i / n), each its part by the log law, over a grey wall at
// zb + 0.5. Cell i % 3 == 0 is one full-mask sample; the others are two samples of complementary
// masks (left and right halves for i % 3 == 1, top and bottom for i % 3 == 2) with the same alpha
// and different light, as the renderer's collapse keeps them where a gobo's edge crosses the
// pixel. The same pixel everywhere: a blur of it is the image itself.
DeepImage partialMaskHaze(int w, int h, double zf, double zb, int n) {
    const double alpha = 0.6;
    const double full[3] = {0.2, 0.2, 0.1}, lit[3] = {0.5, 0.1, 0.1}, dark[3] = {0.02, 0.3, 0.05};
    std::vector<S> pixel;
    for (int i = 0; i < n; ++i) {
        const double a = zf * std::pow(zb / zf, double(i) / n);
        const double b = i + 1 == n ? zb : zf * std::pow(zb / zf, double(i + 1) / n);
        const SplitAlpha p = splitSample(alpha, false, zf, zb, a, b);
        auto add = [&](const double* c, Mask m) {
            pixel.push_back({float(a), float(b), float(c[0] * p.colorFactor),
                             float(c[1] * p.colorFactor), float(c[2] * p.colorFactor),
                             float(p.alpha), m, kFlagsNone});
        };
        if (i % 3 == 0) {
            add(full, 0);
        } else {
            const Mask m = i % 3 == 1 ? kLeft : kTop;
            add(lit, m);
            add(dark, ~m);
        }
    }
    pixel.push_back(
        {float(zb + 0.5), float(zb + 0.5), 0.5f, 0.5f, 0.5f, 1.0f, 0, kFlagHardSurface});
    return makeImage(w, h, std::vector<std::vector<S>>(std::size_t(w * h), pixel));
}

// Largest difference over R, G, B and A between two images at pixel (x, y).
double difference(const FlatImage& a, const FlatImage& b, int x, int y) {
    double d = 0;
    for (const char* name : {"R", "G", "B", "A"})
        d = std::max(
            d, double(std::abs(a.at(a.findChannel(name), x, y) - b.at(b.findChannel(name), x, y))));
    return d;
}

} // namespace

TEST(DefocusMasks, PartialMaskHazeOfDifferingLightKeepsItsLight) {
    // Every sample has the same density, so each subpixel's flatten is linear in the colours and
    // the pixel's flatten after any blur that keeps energy is the input's. A pixel's pieces of
    // one slice with overlapping but different masks (a full-mask cell between two split ones)
    // must composite per subpixel, not go to parallel layers that add their neighbours' pieces
    // side by side and composite over one another. Float rounding is about 1e-7 a value.
    const int w = 16, h = 16;
    struct Case {
        double zf, zb, focus, depth, radius;
        int cells;
    };
    // A haze crossing many slices (CoC 1.6 to 2.9 px) and a thin one inside one slice (1.5 to
    // 2.25 px), cut into 6 and 12 cells.
    const Case cases[] = {{3, 12, 2, 12, 2.9, 6},
                          {3, 12, 2, 12, 2.9, 12},
                          {8.5, 9.5, 4, 7.5, 1.34, 6},
                          {8.5, 9.5, 4, 7.5, 1.34, 12}};
    for (const Case& c : cases) {
        const DeepImage haze = partialMaskHaze(w, h, c.zf, c.zb, c.cells);
        const DefocusCamera cam = cameraFor(w, c.focus, c.depth, c.radius);
        const FlatImage pinhole = flatten(haze);
        const FlatImage dof = defocusFlat(haze, cam);
        std::string signedDiff; // dof - pinhole, R G B A
        for (const char* name : {"R", "G", "B", "A"})
            signedDiff += " " + std::to_string(dof.at(dof.findChannel(name), 8, 8) -
                                               pinhole.at(pinhole.findChannel(name), 8, 8));
        EXPECT_LT(difference(dof, pinhole, 8, 8), 1e-5)
            << c.zf << " to " << c.zb << ", " << c.cells << " cells:" << signedDiff;
    }
}

TEST(DefocusMasks, PerRayHazeCutAtDepthsOfItsOwnKeepsItsLightWhenSliced) {
    // A render without the volume depth grid: every ray (here four, a quadrant of the pixel each)
    // has its own segments of the haze, cut at depths of its own (a quarter of a step apart from
    // ray to ray), over a grey wall; the same pixel everywhere. The slices cut every piece on one
    // grid, so the defocused pixel is the input's (float rounding, about 1e-7). Without slices
    // the defocus is known to miss it (docs/defocus.md, "Without the depth grid, over the whole
    // frame": every ray's k-th segment goes to parallel layer k, and compositing the rays' mean
    // alphas layer over layer differs from the mean of the rays' composites by the covariance of
    // their segments' alphas; G and B 1.4e-3 and 2.9e-3 off with two segments a ray, 1.1e-4 and
    // 2.2e-4 with 8), which shows the case is one the layering must get right.
    const int w = 16, h = 16;
    const double zf = 3, zb = 12, alpha = 0.6;
    const Mask quadrant[4] = {0x000000000F0F0F0FULL, 0x00000000F0F0F0F0ULL, 0x0F0F0F0F00000000ULL,
                              0xF0F0F0F000000000ULL};
    const DefocusCamera cam = cameraFor(w, 2.0, 12.0, 2.9);
    DefocusOptions unsliced;
    unsliced.volumeSlicePx = 0;
    for (int n : {2, 4, 8}) {
        std::vector<S> pixel;
        for (int r = 0; r < 4; ++r) {
            std::vector<double> cuts = {zf};
            for (int i = 1; i < n; ++i) cuts.push_back(zf * std::pow(zb / zf, (i + 0.25 * r) / n));
            cuts.push_back(zb);
            for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
                const SplitAlpha p = splitSample(alpha, false, zf, zb, cuts[i], cuts[i + 1]);
                pixel.push_back({float(cuts[i]), float(cuts[i + 1]), float(0.3 * p.colorFactor),
                                 float(0.2 * p.colorFactor), float(0.1 * p.colorFactor),
                                 float(p.alpha), quadrant[r], kFlagsNone});
            }
        }
        pixel.push_back({12.5f, 12.5f, 0.5f, 0.5f, 0.5f, 1.0f, 0, kFlagHardSurface});
        const DeepImage haze =
            makeImage(w, h, std::vector<std::vector<S>>(std::size_t(w * h), pixel));
        const FlatImage pinhole = flatten(haze);
        EXPECT_LT(difference(defocusFlat(haze, cam), pinhole, 8, 8), 1e-5) << n << " segments";
        EXPECT_GT(difference(defocusFlat(haze, cam, unsliced), pinhole, 8, 8), 5e-5)
            << n << " segments, unsliced";
    }
}
