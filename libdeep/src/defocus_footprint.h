// Circles of confusion on an integer lattice (the subpixel grid, or the pixel grid for the gather
// preview), for defocus(). A footprint is the set of lattice offsets (dx, dy), y down, whose lens
// point (dx / s, -dy / s) lies in the unit aperture, s the signed scale in lattice units; rows
// are intervals (the shapes are convex), computed the same way everywhere so that a footprint's
// count and its rasterisation agree exactly (energy is conserved to rounding).
#pragma once

#include <deep/defocus.h>

#include <array>
#include <cstdint>
#include <vector>

namespace deep::detail {

/// Inclusive lattice interval; empty when lo > hi.
struct Span {
    int lo = 0, hi = -1;
    bool empty() const { return lo > hi; }
};

/// The unit aperture in lens coordinates (u right, v up): the disk, or a regular polygon with its
/// vertices on the unit circle.
class ApertureShape {
public:
    explicit ApertureShape(const Aperture& aperture);
    bool isDisk() const { return planes_.empty(); }
    /// The u interval of the shape at height v; false when the line misses it.
    bool uRange(double v, double& u0, double& u1) const;

private:
    std::vector<std::array<double, 3>> planes_; // a u + b v <= c, one per edge
};

class Footprint {
public:
    enum Cover { Empty, Partial, Full };

    /// `scale`: signed lattice units per unit of lens coordinate (the CoC radius when positive).
    Footprint(const ApertureShape& shape, double scale);
    /// Offsets dx inside at row dy.
    Span row(int dy) const;
    /// row(dy0 + i) for i in [0, n), into out.
    void rows(int dy0, int n, Span* out) const;
    /// |dx| and |dy| of every offset inside are at most this.
    int reach() const { return reach_; }
    /// Number of lattice offsets inside (at least 1: the centre is always inside).
    std::uint64_t count() const;
    /// How the footprint covers the offsets [x0, x1] x [y0, y1] (exact, by rows).
    Cover classify(int x0, int x1, int y0, int y1) const;

private:
    const ApertureShape* shape_;
    double scale_;
    std::int64_t radius2_ = 0; // disk: floor(scale^2), inside iff dx^2 + dy^2 <= radius2_
    int reach_ = 0;
};

} // namespace deep::detail
