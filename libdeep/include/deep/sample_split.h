// Splitting one sample by depth: the part of a sample between two depths, as deep-semantics.md
// section 2 defines it. Shared by crop, tidy and flatten so that they all cut samples alike.
//
// A sample has front zf, back zb >= zf, alpha a and premultiplied colour c. With
// x(z) = clamp((z - zf) / (zb - zf), 0, 1) its cumulative alpha is
//   log (volumetric, flags without 0x01):  A(z) = 1 - (1 - a)^x(z)
//   linear (hard surface, flag 0x01):      A(z) = a * x(z)
// and its cumulative colour C(z) = c * A(z) / a (c * x(z) when a == 0: pure emission). The part
// between depths u < v is the sample that, composited under the part in front of u, gives the
// whole up to v:
//   alpha(u, v) = (A(v) - A(u)) / (1 - A(u))      colour(u, v) = (C(v) - C(u)) / (1 - A(u))
// so "front over back" of the two parts cut at any depth gives back the original sample.
//
// Edge cases:
// - Point sample (zf == zb): x is a step that is 1 from zf on, so a part (u, v] holds the whole
//   sample when u < zf <= v and nothing otherwise. Parts are half-open at the front: cutting at
//   zf itself leaves the whole sample in the front part.
// - Empty range (v <= u): alpha 0, colour factor 0.
// - Log with a == 1 (OpenEXR's rule): every non-empty part is kept whole, alpha 1 and colour c.
// - Log with a below FLT_MIN (including 0): split linearly (alpha a*dx, colour c*dx), since the
//   exponential form underflows there.
// - Linear with a == 1: the part behind the point where A reaches 1 is empty.
// Alpha outside [0, 1] is clamped; callers sanitise NaN before splitting.
#pragma once

namespace deep {

/// The part of a sample between two depths: its alpha, and the factor that turns the whole
/// sample's colour c into the part's colour (colour(u, v) = c * colourFactor).
struct SplitAlpha {
    double alpha = 0.0;
    double colorFactor = 0.0;
};

/// x(z): where depth z falls in [zf, zb], in [0, 1]; for a point sample 0 before zf, 1 from zf on.
double depthFraction(double zf, double zb, double z);

/// The part (u, v] of a sample of alpha `alpha` over [zf, zb]; log interpolation unless
/// `hardSurface`. Computed in double with log1p/expm1.
SplitAlpha splitSample(double alpha, bool hardSurface, double zf, double zb, double u, double v);

/// The same, given the depth fractions xu = x(u) <= xv = x(v) directly.
SplitAlpha splitFraction(double alpha, bool hardSurface, double xu, double xv);

} // namespace deep
