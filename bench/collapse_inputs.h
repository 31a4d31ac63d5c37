// Dense deep images for the collapse measurements: a sample per subpixel hit, as a ray tracer
// that keeps every camera ray's hits writes them (8x8 rays a pixel).
#pragma once

#include <deep/deep_image.h>

#include <cstdint>

namespace bench {

/// Five tilted, textured, overlapping surfaces (two of them transparent, alpha 0.4 and 0.7) over
/// an opaque ground, each with straight edges across the image, seen through a fog slab (a log
/// segment a ray, density varying smoothly). Channels R, G, B, A (HALF, as renderers write them),
/// N.x, N.y, N.z (FLOAT, the surface normal, 0 in the fog) and a UINT "id" (one per object). Every
/// sample has a one-bit mask; surfaces are hard-surface point samples, the fog is volumetric.
deep::DeepImage makeDenseHits(int width, int height, std::uint64_t seed = 11);

/// A probe to composite into `image` before flattening, to see what collapsing did to depth: per
/// pixel one hard-surface sample (full mask, alpha 0.5, grey) whose depth sweeps the image's
/// depth range diagonally across the image. Channels R, G, B, A.
deep::DeepImage makeProbe(const deep::DeepImage& image);

} // namespace bench
