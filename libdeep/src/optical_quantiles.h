// The depths that cut a pixel's optical depth into equal parts, for the volume bins
// (docs/collapse.md, "Volume bins"): volume k spreads density[k] uniformly over [zf[k], zb[k]],
// F(z) is the optical depth in front of z, and quantile q (q = 1 .. bins - 1) is the depth where
// F reaches total * q / bins, kept only where it lies strictly between two of the volumes' depths
// (a quantile on a front or back adds nothing to the runs' boundaries). Internal to the library.
#pragma once

#include <cstdint>
#include <vector>

namespace deep::detail {

class OpticalQuantiles {
public:
    /// Appends the quantiles to `out`. F at the edges of n equal cells over the depths comes from
    /// each cell's sums of the density's changes and of their moments (F(E) = E S - M over the
    /// fronts and backs at or before E: two adds a depth, no sort); then only a cell holding a
    /// quantile is swept over its own fronts and backs in depth order, as a sweep over all of
    /// them in depth order would (`sorted`). The same depths to the rounding of the sums.
    void compute(const float* zf, const float* zb, const std::uint32_t* index, std::size_t n,
                 const double* density, double total, int bins, std::vector<double>& out);
    /// The reference: every front and back in depth order, swept once.
    void sorted(const float* zf, const float* zb, const std::uint32_t* index, std::size_t n,
                const double* density, double total, int bins, std::vector<double>& out);

private:
    struct Event {
        std::uint32_t cell; // the target's place in targets_ (compute) or 0 (sorted)
        std::uint32_t back; // 0: a front, 1: a back (fronts first where depths tie)
        double z, d;
        bool operator<(const Event& o) const {
            if (cell != o.cell) return cell < o.cell;
            if (z != o.z) return z < o.z;
            return back < o.back;
        }
    };
    /// Sweeps events [begin, end) (in depth order) from depth z with optical depth cum in front
    /// and density slope; `open` ends: the first and last interval may hold a quantile at their
    /// end depths (a cell's edges are not depths of the volumes).
    void sweep(const Event* begin, const Event* end, double z, double cum, double slope,
               double last, bool open, double total, int bins, int& next,
               std::vector<double>& out) const;
    std::vector<double> slope_, moment_;
    std::vector<std::uint32_t> cells_;   // per volume: its front's and back's cells
    std::vector<std::uint32_t> mark_;    // per cell: 1 + its place in targets_, or 0
    std::vector<std::uint32_t> targets_; // the cells holding a quantile, ascending
    std::vector<double> startCum_, startSlope_;
    std::vector<Event> events_;
};

} // namespace deep::detail
