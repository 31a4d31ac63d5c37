// One subpixel of a pixel: the samples covering it, its flattened value, and alpha and
// transmittance along depth through it, from the exact model (docs/flatten.md): both curves are
// deep::flatten of the subpixel's samples cut at each depth with deep::cropDepth, so they are
// what the library computes, overlaps, hard surfaces, mattes and additive samples included.
#pragma once

#include "pixel_dump.h"

namespace exrdeepview {

/// `points` depths evenly spread over the samples' depth range (plus a margin), and every
/// sample's Z and ZBack. At depth z: "alpha" is the flattened alpha of what lies at or in front
/// of z; "transmittance" is 1 minus that alpha with mattes counted as ordinary samples (a
/// holdout blocks light like any sample). Samples are listed by their file_index, in depth order.
/// Throws deep::Error when (x, y) is outside the data window or (sx, sy) outside 0..7.
deeptools::PixelJson subpixelCurve(const deep::DeepImage& image, int x, int y, int sx, int sy,
                                   int points = 96);

} // namespace exrdeepview
