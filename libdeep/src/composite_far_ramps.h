// The far hard surfaces of a sweep as one running product of their ramps (composite_sweep.cpp).
// Internal to the library; tested in composite_far_ramps_test.cpp.
#pragma once

#include <cstddef>
#include <vector>

namespace deep::detail {

/// Hard surfaces active in a stretch of depth whose ramps have their roots far beyond it. A hard
/// surface's transmittance 1 - A_j(z) = (r_j - z) / (r_j - zf_j) falls linearly to 0 at its root
/// r_j = zf_j + L_j / a_j (its back when a_j = 1, farther otherwise). With every root at least
/// `radius` beyond the centre c and y = (z - c) / radius <= kRatio:
///
///     sum_j log((r_j - z) / (r_j - c)) = -sum_p s_p y^p / p
///     sum_j w_j / (r_j - z)            =  sum_p s_{w,p} y^(p-1) / radius
///
/// with the power sums s_p = sum_j q_j^p, s_{w,p} = sum_j w_j q_j^p, q_j = radius / (r_j - c)
/// in (0, 1] (no overflow at any depth scale), p = 1..kTerms (the rest is below
/// count * kRatio^kTerms / kTerms ~ 5e-21 count). A surface joins or leaves by adding or
/// subtracting its terms: no division by its factor (the unstable direction of synthetic
/// division), and the error a subtraction leaves is absolute, eps times terms each below
/// kRatio^p y^p at the evaluation point, so the product keeps a relative error of about
/// eps * (surfaces added since the sums were built).
struct FarRamps {
    static constexpr int kTerms = 20;
    static constexpr double kRatio = 0.125;

    double centre = 0.0, radius = 0.0;
    double reach = 0.0;       ///< valid for z - centre <= reach (kRatio times the nearest root)
    int rows = 0;             ///< 2 + colours: the transmittance, alpha, then each colour
    std::vector<double> sums; ///< rows x kTerms, row-major
    std::size_t count = 0;    ///< surfaces in the sums
    std::size_t removed = 0;  ///< surfaces taken out since they were built

    /// Empty sums around `centre` for roots at least `radius` beyond it.
    void reset(double centre, double radius, int colours);
    /// Adds (sign 1) or removes (sign -1) a surface whose root lies `distance` >= radius beyond
    /// the centre, with alpha weight `alphaWeight` (1, or 0 for a matte) and colour weights.
    void add(double distance, double alphaWeight, const double* colourWeight, double sign);
    /// sum_j log((r_j - z) / (r_j - c)) at y = (z - c) / radius.
    double logProduct(double y) const;
    /// sum_p s_{row,p} y^(p-1): sum_j w_j / (r_j - z) times radius.
    double rate(int row, double y) const;
};

} // namespace deep::detail
