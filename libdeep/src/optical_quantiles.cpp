#include "optical_quantiles.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {

void OpticalQuantiles::sweep(const Event* begin, const Event* end, double z, double cum,
                             double slope, double last, bool open, double total, int bins,
                             int& next, std::vector<double>& out) const {
    double target = total * next / bins;
    for (const Event* e = begin;; ++e) {
        const bool pseudo = e == end; // the interval from the last depth to the cell's edge
        if (pseudo && !open) break;
        const double ze = pseudo ? last : e->z;
        const double grown = cum + slope * (ze - z);
        while (next < bins && slope > 0.0 && target < grown) {
            const double at = z + (target - cum) / slope;
            const bool afterStart = open && e == begin ? at >= z : at > z;
            if (afterStart && (pseudo ? at <= ze : at < ze)) out.push_back(at);
            ++next;
            target = total * next / bins;
        }
        if (pseudo) break;
        cum = grown;
        z = ze;
        slope = std::max(0.0, slope + e->d);
    }
}

void OpticalQuantiles::sorted(const float* zf, const float* zb, const std::uint32_t* index,
                              std::size_t n, const double* density, double total, int bins,
                              std::vector<double>& out) {
    if (n == 0 || !(total > 0.0) || bins <= 1) return;
    events_.clear();
    for (std::size_t k = 0; k < n; ++k) {
        events_.push_back({0, 0, double(zf[index[k]]), density[k]});
        events_.push_back({0, 1, double(zb[index[k]]), -density[k]});
    }
    std::sort(events_.begin(), events_.end());
    int next = 1;
    sweep(events_.data(), events_.data() + events_.size(), events_.front().z, 0.0, 0.0, 0.0, false,
          total, bins, next, out);
}

void OpticalQuantiles::compute(const float* zf, const float* zb, const std::uint32_t* index,
                               std::size_t n, const double* density, double total, int bins,
                               std::vector<double>& out) {
    if (n == 0 || !(total > 0.0) || bins <= 1) return;
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (std::size_t k = 0; k < n; ++k) {
        lo = std::min(lo, double(zf[index[k]]));
        hi = std::max(hi, double(zb[index[k]]));
    }
    // A cell a volume: with fewer, consecutive fronts add into one cell more often, a chain
    // through memory (n / 4 cells measured 4% slower over the whole collapse of the fog frame).
    const std::size_t cells = n;
    const double scale = double(cells) / (hi - lo);
    if (!(scale > 0.0) || !std::isfinite(scale) || !std::isfinite(hi - lo))
        return sorted(zf, zb, index, n, density, total, bins, out);
    // A depth's cell; (z - lo) * scale is in [0, cells] (or not a number: the last cell).
    const auto cellOf = [&](double z) {
        const double t = (z - lo) * scale;
        return t < double(cells) ? std::uint32_t(t) : std::uint32_t(cells - 1);
    };
    const auto edge = [&](std::size_t c) { return c >= cells ? hi : lo + double(c) / scale; };
    slope_.assign(cells, 0.0);
    moment_.assign(cells, 0.0);
    cells_.resize(2 * n);
    for (std::size_t k = 0; k < n; ++k) {
        const double a = zf[index[k]], b = zb[index[k]], d = density[k];
        const std::uint32_t ca = cellOf(a), cb = cellOf(b);
        slope_[ca] += d;
        moment_[ca] += d * a;
        slope_[cb] -= d;
        moment_[cb] -= d * b;
        cells_[2 * k] = ca;
        cells_[2 * k + 1] = cb;
    }
    // The cells whose end passes a quantile, with F and the density at their start.
    targets_.clear();
    startCum_.clear();
    startSlope_.clear();
    int q = 1;
    double target = total * q / bins, s = 0.0, m = 0.0;
    for (std::size_t c = 0; c < cells && q < bins; ++c) {
        const double s1 = s + slope_[c], m1 = m + moment_[c], f1 = edge(c + 1) * s1 - m1;
        if (target < f1) {
            targets_.push_back(std::uint32_t(c));
            startCum_.push_back(c == 0 ? 0.0 : edge(c) * s - m);
            startSlope_.push_back(std::max(0.0, s));
            while (q < bins && target < f1) target = total * ++q / bins;
        }
        s = s1;
        m = m1;
    }
    if (targets_.empty()) return;
    // Their fronts and backs, in depth order cell by cell.
    mark_.assign(cells, 0);
    for (std::size_t t = 0; t < targets_.size(); ++t) mark_[targets_[t]] = std::uint32_t(t + 1);
    events_.clear();
    for (std::size_t k = 0; k < n; ++k) {
        if (const std::uint32_t t = mark_[cells_[2 * k]])
            events_.push_back({t - 1, 0, double(zf[index[k]]), density[k]});
        if (const std::uint32_t t = mark_[cells_[2 * k + 1]])
            events_.push_back({t - 1, 1, double(zb[index[k]]), -density[k]});
    }
    std::sort(events_.begin(), events_.end());
    int next = 1;
    const Event* e = events_.data();
    const Event* end = e + events_.size();
    for (std::size_t t = 0; t < targets_.size(); ++t) {
        const Event* f = e;
        while (f != end && f->cell == t) ++f;
        const std::size_t c = targets_[t];
        sweep(e, f, edge(c), startCum_[t], startSlope_[t], edge(c + 1), true, total, bins, next,
              out);
        e = f;
    }
}

} // namespace deep::detail
