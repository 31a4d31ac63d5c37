// Writes the example deep files in samples/ from analytic shapes, so they can be regenerated
// and checked: `deep_make_samples OUTPUT_DIR`. Every sample carries an exact 8x8 subpixel mask.
//
//   two_surfaces.exr   the paper's test pixel, cases A and B side by side (2x1 pixels)
//   intersection.exr   a red and a blue opaque disc tilted in depth and crossing each other along
//                      a diagonal, over a grey card: where masks matter (the intersection line)
#include <deep/exr_io.h>
#include <deep/image_builder.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace deep;

namespace {

struct Sample {
    float zf, zb, r, g, b, a;
    Mask mask;
    Flags flags;
};

DeepImage build(int w, int h, const std::vector<std::vector<Sample>>& pixels) {
    DeepImage shape(Box2i({0, 0}, {w - 1, h - 1}), {{"R", ChannelType::Half},
                                                    {"G", ChannelType::Half},
                                                    {"B", ChannelType::Half},
                                                    {"A", ChannelType::Half}});
    shape.setHasMasks(true);
    shape.setHasZBack(true);
    const int R = shape.findChannel("R"), G = shape.findChannel("G"), B = shape.findChannel("B"),
              A = shape.findChannel("A");
    return buildImage(shape, [&](int y0, int y1, SampleBlock& block) {
        for (std::size_t p = std::size_t(y0) * std::size_t(w); p < std::size_t(y1) * std::size_t(w);
             ++p) {
            for (const Sample& s : pixels[p]) {
                const std::size_t k = block.addSample(s.zf, s.zb, s.mask, s.flags);
                block.floatValues[std::size_t(R)][k] = s.r;
                block.floatValues[std::size_t(G)][k] = s.g;
                block.floatValues[std::size_t(B)][k] = s.b;
                block.floatValues[std::size_t(A)][k] = s.a;
            }
            block.endPixel();
        }
    });
}

// A disc tilted in depth: z varies linearly across it, so two such discs intersect along a line.
struct Disc {
    double cx, cy, radius, z0, dzdx, dzdy; // centre and radius in pixels; depth at the centre, slopes
    float r, g, b;
    bool inside(double x, double y) const { return (x - cx) * (x - cx) + (y - cy) * (y - cy) <= radius * radius; }
    double depth(double x, double y) const { return z0 + dzdx * (x - cx) + dzdy * (y - cy); }
};

void intersection(const std::string& path) {
    const int w = 160, h = 120;
    // Slopes in x and y make the line where the discs cross a diagonal: aliased without masks.
    const Disc discs[2] = {{62, 60, 44, 10.0, 0.06, 0.06, 0.9f, 0.15f, 0.1f},
                           {98, 60, 44, 10.0, -0.06, -0.02, 0.1f, 0.25f, 0.9f}};
    std::vector<std::vector<Sample>> pixels(std::size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            auto& px = pixels[std::size_t(y * w + x)];
            // Each disc's subpixels, split into the ones where it is the nearest surface and the
            // hidden ones: a renderer that keeps hidden surfaces writes both.
            for (int d = 0; d < 2; ++d) {
                Mask mask = 0;
                double zmin = 1e30, zmax = -1e30;
                for (int sy = 0; sy < 8; ++sy)
                    for (int sx = 0; sx < 8; ++sx) {
                        const double X = x + (sx + 0.5) / 8.0, Y = y + 1.0 - (sy + 0.5) / 8.0; // sy counts up
                        if (!discs[d].inside(X, Y)) continue;
                        mask = setSubpixel(mask, sx, sy);
                        zmin = std::min(zmin, discs[d].depth(X, Y));
                        zmax = std::max(zmax, discs[d].depth(X, Y));
                    }
                if (!mask) continue;
                // Hard-surface sample spanning the depths the disc has over the pixel.
                const Disc& c = discs[d];
                px.push_back({float(zmin), float(zmax), c.r, c.g, c.b, 1.0f, mask, kFlagHardSurface});
            }
            // The grey card behind everything, full coverage.
            px.push_back({20.0f, 20.0f, 0.18f, 0.18f, 0.18f, 1.0f, kMaskFull, kFlagHardSurface});
        }
    writeDeepImage(path, build(w, h, pixels));
}

void twoSurfaces(const std::string& path) {
    // Pixel 0 = case A (red in front of blue on the same half), pixel 1 = case B (opposite halves).
    writeDeepImage(path, build(2, 1, {{{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kFlagHardSurface},
                                       {2, 2, 0, 0, 1, 1, kMaskLeftHalf, kFlagHardSurface}},
                                      {{1, 1, 1, 0, 0, 1, kMaskLeftHalf, kFlagHardSurface},
                                       {2, 2, 0, 0, 1, 1, kMaskRightHalf, kFlagHardSurface}}}));
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: deep_make_samples OUTPUT_DIR\n");
        return 2;
    }
    try {
        const std::string dir = argv[1];
        twoSurfaces(dir + "/two_surfaces.exr");
        intersection(dir + "/intersection.exr");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "deep_make_samples: %s\n", e.what());
        return 1;
    }
    return 0;
}
