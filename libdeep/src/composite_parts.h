// Pieces shared by the two paths of the compositing kernel (composite_kernel.cpp's direct path and
// composite_sweep.cpp's sweep): the front-to-back state, coincident pieces by the merge rule, and
// the closed-form integrals of an interval that holds hard surfaces. Internal to the library.
#pragma once

#include "composite_kernel.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace deep::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

inline bool isHard(std::uint8_t k) {
    return k & kKindHard;
}
inline bool isMatte(std::uint8_t k) {
    return k & kKindMatte;
}

/// -log(1 - a), the optical depth of a log sample of alpha a (infinite for a == 1).
inline double opticalDepth(double a) {
    return a >= 1.0 ? kInf : -std::log1p(-a);
}

/// State of a front-to-back composite.
struct Accum {
    double T = 1.0;
    double alpha = 0.0;
    double zNearest = kInf;
};

inline void noteFront(Accum& acc, double zf, double a, std::uint8_t kind) {
    if (a > 0.0 && !isMatte(kind) && acc.T > 0.0 && zf < acc.zNearest) acc.zNearest = zf;
}

/// Coincident pieces (point samples at one depth, or the slices of a numeric step) combine by
/// the merge rule: total alpha 1 - prod(1 - a_i); each piece's share of it is u_i / U with
/// u_i = -log(1 - a_i); colour c_i / a_i per unit of share (c_i itself for a_i == 0, the limit).
/// pieceAlpha/pieceColor hold n pieces; matte pieces absorb but add nothing. With `out`, piece i's
/// share goes to position[i] of the contributions.
void compositeCoincident(Accum& acc, std::size_t n, const double* pieceAlpha,
                         const double* pieceColor, const std::uint8_t* pieceKind, int nc,
                         double* colorOut, const SampleContributions* out = nullptr,
                         const std::uint32_t* position = nullptr);

/// The integrals over t in [0, 1] of an interval with log rate S and m hard surfaces whose
/// transmittance falls as 1 - beta_j t: returns J0 = integral of exp(-S t) prod_j (1 - beta_j t)
/// and writes Jj[j] = the same without factor j. Closed form up to 12 hard surfaces (O(m^3)),
/// composite Gauss-Legendre above (O(m (m + S))).
double hardIntervalIntegrals(double S, const double* beta, int m, double* Jj);

/// hardIntervalIntegrals() by composite 16-point Gauss-Legendre alone (8 points up to Lambda = 2),
/// with the panels where the integrand is: as many as its decay rate Lambda = S + sum beta_j
/// needs (1 + Lambda / 8), over
/// [0, 1] or, when Lambda exceeds 45, over [0, 44 / (Lambda - 1)] only (what lies beyond is below
/// 1e-19). At most 6 panels whatever m and S: O(m) an interval. Writes the nodes used to `nodes`.
double hardIntervalQuadrature(double S, const double* beta, int m, double* Jj, int* nodes);

/// A composite Gauss-Legendre rule over [0, tEnd]: `panels` equal panels, each with the `n`
/// nodes x[g] (in [0, 1]) and weights w[g].
struct QuadratureRule {
    int panels, n;
    double tEnd;
    const double* x;
    const double* w;
};

/// hardIntervalQuadrature()'s rule for an integrand of decay rate `lambda` at 0: 8 nodes over
/// [0, 1] up to lambda = 2, else panels of 16 as described there.
QuadratureRule quadratureRule(double lambda);

} // namespace deep::detail
