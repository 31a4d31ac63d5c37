// transform() against rendering the scene with the camera moved, on an analytic scene of
// overlapping discs (hard surfaces, some half transparent) rendered with exact 8x8 masks. The
// reference is the scene's box-filtered image computed with 32 x 32 points a pixel. Compared:
// flatten(transform(deep)) with each filter, and the flat route transform(flatten(deep)) (each
// output subpixel centre takes the flat input pixel under it, as a 2D compositor's area resample
// does). Figures are quoted in docs/transform.md.
#include <deep/flatten.h>
#include <deep/transform.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

using namespace deep;

namespace {

struct Disc {
    double x, y, r, z, a, red, green, blue;
};

struct Scene {
    int width = 96, height = 64;
    std::vector<Disc> discs;
};

Scene makeScene(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Scene s;
    for (int i = 0; i < 16; ++i)
        s.discs.push_back({u(rng) * s.width, u(rng) * s.height, 3 + 11 * u(rng),
                           1 + i + 0.5 * u(rng), u(rng) < 0.7 ? 1.0 : 0.5, u(rng), u(rng), u(rng)});
    return s;
}

bool inside(const Disc& d, double x, double y) {
    return (x - d.x) * (x - d.x) + (y - d.y) * (y - d.y) < d.r * d.r;
}

// The scene seen through `m` (a point p of the output sees the scene at m^-1 p), as a deep image
// over `window` with one hard-surface sample per disc and pixel, masks from the subpixel centres.
DeepImage render(const Scene& s, const Affine2D& m, const Box2i& window) {
    const Affine2D inv = m.inverse();
    DeepImage image(window, Box2i(Imath::V2i(0, 0), Imath::V2i(s.width - 1, s.height - 1)),
                    {{"R", ChannelType::Float},
                     {"G", ChannelType::Float},
                     {"B", ChannelType::Float},
                     {"A", ChannelType::Float}});
    struct Sample {
        std::size_t disc;
        Mask mask;
    };
    std::vector<std::vector<Sample>> pixels(image.pixelCount());
    for (int y = window.min.y; y <= window.max.y; ++y)
        for (int x = window.min.x; x <= window.max.x; ++x)
            for (std::size_t i = 0; i < s.discs.size(); ++i) {
                Mask mask = 0;
                for (int sy = 0; sy < 8; ++sy)
                    for (int sx = 0; sx < 8; ++sx) {
                        const double px = x + (sx + 0.5) / 8, py = y + 1 - (sy + 0.5) / 8;
                        if (inside(s.discs[i], inv.a * px + inv.b * py + inv.c,
                                   inv.d * px + inv.e * py + inv.f))
                            mask |= subpixelBit(sx, sy);
                    }
                if (mask) pixels[image.pixelIndex(x, y)].push_back({i, mask});
            }
    std::vector<std::uint32_t> counts;
    for (const auto& p : pixels) counts.push_back(std::uint32_t(p.size()));
    image.setSampleCounts(counts);
    std::size_t k = 0;
    for (const auto& p : pixels)
        for (const Sample& smp : p) {
            const Disc& d = s.discs[smp.disc];
            image.zFront()[k] = image.zBack()[k] = float(d.z);
            image.masks()[k] = smp.mask;
            image.flags()[k] = kFlagHardSurface;
            image.channelData(0)[k] = float(d.a * d.red);
            image.channelData(1)[k] = float(d.a * d.green);
            image.channelData(2)[k] = float(d.a * d.blue);
            image.channelData(3)[k] = float(d.a);
            ++k;
        }
    image.setHasMasks(true);
    return image;
}

// The box-filtered picture of the scene through `m`: 32 x 32 points a pixel, discs composited
// front to back at each point.
FlatImage reference(const Scene& s, const Affine2D& m, const Box2i& window) {
    const Affine2D inv = m.inverse();
    FlatImage f(window, window, {"R", "G", "B", "A"});
    std::vector<std::size_t> order(s.discs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return s.discs[a].z < s.discs[b].z; });
    const int n = 32;
    for (int y = window.min.y; y <= window.max.y; ++y)
        for (int x = window.min.x; x <= window.max.x; ++x) {
            double rgba[4] = {0, 0, 0, 0};
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    const double px = x + (i + 0.5) / n, py = y + (j + 0.5) / n;
                    const double qx = inv.a * px + inv.b * py + inv.c,
                                 qy = inv.d * px + inv.e * py + inv.f;
                    double T = 1;
                    for (std::size_t k : order) {
                        const Disc& d = s.discs[k];
                        if (!inside(d, qx, qy)) continue;
                        rgba[0] += T * d.a * d.red, rgba[1] += T * d.a * d.green,
                            rgba[2] += T * d.a * d.blue;
                        rgba[3] += T * d.a;
                        T *= 1 - d.a;
                    }
                }
            for (int c = 0; c < 4; ++c) f.at(c, x, y) = float(rgba[c] / (n * n));
        }
    return f;
}

// As transformFlat in transform_files_test.cpp: the flat input pixel under each output subpixel
// centre, averaged.
FlatImage transformFlat(const FlatImage& in, const Affine2D& m, const Box2i& window) {
    const Affine2D inv = m.inverse();
    FlatImage out(window, window, in.channelNames());
    const Box2i& dw = in.dataWindow();
    for (int y = window.min.y; y <= window.max.y; ++y)
        for (int x = window.min.x; x <= window.max.x; ++x)
            for (int j = 0; j < 8; ++j)
                for (int i = 0; i < 8; ++i) {
                    const double px = x + (i + 0.5) / 8, py = y + (j + 0.5) / 8;
                    const double u = std::floor(inv.a * px + inv.b * py + inv.c),
                                 v = std::floor(inv.d * px + inv.e * py + inv.f);
                    if (u < dw.min.x || u > dw.max.x || v < dw.min.y || v > dw.max.y) continue;
                    for (int c = 0; c < in.channelCount(); ++c)
                        out.at(c, x, y) += in.at(c, int(u), int(v)) / 64.0f;
                }
    return out;
}

FlatImage flat(const DeepImage& image) {
    FlattenOptions o;
    o.depth = false;
    return flatten(image, o);
}

struct Error {
    double edgeMean = 0, edgeMax = 0, interiorMean = 0;
    std::size_t edges = 0;
};

// Per pixel the largest |a - ref| over RGBA inside `window`; "edge" pixels are those where the
// reference render has a partial mask (an occlusion or silhouette edge).
Error error(const FlatImage& a, const FlatImage& ref, const DeepImage& truthDeep,
            const Box2i& window) {
    Error e;
    std::size_t interior = 0;
    for (int y = window.min.y; y <= window.max.y; ++y)
        for (int x = window.min.x; x <= window.max.x; ++x) {
            double worst = 0;
            for (int c = 0; c < 4; ++c) {
                const double va = a.dataWindow().intersects(Imath::V2i(x, y)) ? a.at(c, x, y) : 0.0;
                worst = std::max(worst, std::fabs(va - ref.at(c, x, y)));
            }
            bool edge = false;
            const SampleRange r = truthDeep.samples(x, y);
            for (std::size_t k = r.begin; k < r.end(); ++k)
                edge = edge || truthDeep.masks()[k] != kMaskFull;
            if (edge) {
                e.edgeMean += worst, e.edgeMax = std::max(e.edgeMax, worst), ++e.edges;
            } else {
                e.interiorMean += worst, ++interior;
            }
        }
    e.edgeMean /= double(std::max<std::size_t>(1, e.edges));
    e.interiorMean /= double(std::max<std::size_t>(1, interior));
    return e;
}

} // namespace

TEST(TransformScene, DeepTransformBeatsTheFlatRouteAtOcclusionEdges) {
    const Scene scene = makeScene(1);
    const Box2i frame(Imath::V2i(0, 0), Imath::V2i(scene.width - 1, scene.height - 1));
    const DeepImage deep = render(scene, Affine2D(), frame);
    const FlatImage flatIn = flat(deep);
    const double cx = scene.width / 2.0, cy = scene.height / 2.0;
    const struct {
        const char* name;
        Affine2D m;
    } cases[] = {{"translate 0.5,0.25", Affine2D::translate(0.5, 0.25)},
                 {"translate 0.3,0.55", Affine2D::translate(0.3, 0.55)},
                 {"rotate 10", Affine2D::rotate(10, cx, cy)},
                 {"scale 1.37", Affine2D::scale(1.37, 1.37, cx, cy)}};
    for (const auto& c : cases) {
        // Compare inside the frame, away from its border (where content enters from outside).
        const Box2i inner(Imath::V2i(8, 8), Imath::V2i(scene.width - 9, scene.height - 9));
        const FlatImage ref = reference(scene, c.m, frame);
        const DeepImage truth = render(scene, c.m, frame);
        const Error rerender = error(flat(truth), ref, truth, inner);
        TransformOptions box;
        box.filter = TransformFilter::Box;
        const Error nearest = error(flat(transform(deep, c.m)), ref, truth, inner);
        const Error boxed = error(flat(transform(deep, c.m, box)), ref, truth, inner);
        const Error flatRoute = error(transformFlat(flatIn, c.m, frame), ref, truth, inner);
        if (c.m.a == 1 && c.m.b == 0 && c.m.d == 0 && c.m.e == 1 &&
            std::fmod(c.m.c * 8, 1.0) == 0 &&
            std::fmod(c.m.f * 8, 1.0) ==
                0) // subpixel-exact: the same as rendering with the camera moved
            EXPECT_NEAR(nearest.edgeMean, rerender.edgeMean, 1e-9);
        std::printf("%-20s edge pixels %4zu | mean / max error at edges, mean inside: re-render "
                    "%.4f / %.3f, "
                    "%.1e | nearest %.4f / %.3f, %.1e | box %.4f / %.3f, %.1e | flat route %.4f / "
                    "%.3f, %.1e\n",
                    c.name, nearest.edges, rerender.edgeMean, rerender.edgeMax,
                    rerender.interiorMean, nearest.edgeMean, nearest.edgeMax, nearest.interiorMean,
                    boxed.edgeMean, boxed.edgeMax, boxed.interiorMean, flatRoute.edgeMean,
                    flatRoute.edgeMax, flatRoute.interiorMean);
        // At edges the deep route is several times closer to the re-render than the flat route;
        // inside surfaces both deep filters are about as good as re-rendering (the reference's
        // finer points see slivers that 8 x 8 points miss, hence the non-zero interior figures).
        EXPECT_LT(nearest.edgeMean, 0.5 * flatRoute.edgeMean) << c.name;
        EXPECT_LT(boxed.edgeMean, 0.5 * flatRoute.edgeMean) << c.name;
        EXPECT_LT(nearest.interiorMean, 3 * rerender.interiorMean) << c.name;
        EXPECT_LT(boxed.interiorMean, 3 * rerender.interiorMean) << c.name;
        EXPECT_LT(boxed.interiorMean, 0.1 * flatRoute.interiorMean) << c.name;
        // Discs have one depth each, so box fragments of one disc sum (docs/flatten.md).
        EXPECT_LE(boxed.edgeMean, nearest.edgeMean + 1e-9) << c.name;
    }
}
