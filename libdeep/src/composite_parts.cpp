#include "composite_parts.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {
namespace {

// Above this many hard-surface samples active in one interval the polynomial's coefficients lose
// accuracy to cancellation; the interval is then integrated by Gauss-Legendre quadrature.
constexpr int kMaxClosedFormDegree = 12;

// Coefficients of prod_j (1 - beta_j t) over the given betas, skipping index `skip`, into
// poly[0..m].
void productPoly(const double* beta, int m, int skip, double* poly) {
    std::fill(poly, poly + m + 1, 0.0);
    poly[0] = 1.0;
    int deg = 0;
    for (int j = 0; j < m; ++j) {
        if (j == skip) continue;
        for (int k = deg + 1; k >= 1; --k)
            poly[std::size_t(k)] -= beta[j] * poly[std::size_t(k - 1)];
        ++deg;
    }
}

// 16-point Gauss-Legendre on [0, 1].
constexpr int kGaussN = 16;
const double kGaussX[kGaussN] = {
    0.0052995325041750, 0.0277124884633837, 0.0671843988060841, 0.1222977958224985,
    0.1910618777986781, 0.2709916111713863, 0.3591982246103705, 0.4524937450811813,
    0.5475062549188188, 0.6408017753896295, 0.7290083888286137, 0.8089381222013219,
    0.8777022041775016, 0.9328156011939159, 0.9722875115366163, 0.9947004674958250};
const double kGaussW[kGaussN] = {
    0.0135762297058770, 0.0311267619693240, 0.0475792558412464, 0.0623144856277669,
    0.0747979944082884, 0.0845782596975013, 0.0913017075224618, 0.0947253052275343,
    0.0947253052275343, 0.0913017075224618, 0.0845782596975013, 0.0747979944082884,
    0.0623144856277669, 0.0475792558412464, 0.0311267619693240, 0.0135762297058770};

} // namespace

void compositeCoincident(Accum& acc, std::size_t n, const double* pieceAlpha,
                         const double* pieceColor, const std::uint8_t* pieceKind, int nc,
                         double* colorOut, const SampleContributions* out,
                         const std::uint32_t* position) {
    if (n == 0) return;
    if (n == 1) {
        const double a = pieceAlpha[0];
        if (!isMatte(pieceKind[0])) {
            for (int c = 0; c < nc; ++c) colorOut[c] += acc.T * pieceColor[c];
            acc.alpha += acc.T * a;
            if (out) {
                for (int c = 0; c < nc; ++c)
                    out->color[position[0] * std::size_t(nc) + std::size_t(c)] +=
                        acc.T * pieceColor[c];
                out->alpha[position[0]] += acc.T * a;
            }
        }
        acc.T *= 1.0 - a;
        return;
    }
    std::size_t opaque = 0;
    double U = 0.0, keep = 1.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (pieceAlpha[i] >= 1.0)
            ++opaque;
        else
            U += -std::log1p(-pieceAlpha[i]);
        keep *= 1.0 - pieceAlpha[i];
    }
    const double total = opaque ? 1.0 : -std::expm1(-U); // == 1 - keep, without cancellation
    for (std::size_t i = 0; i < n; ++i) {
        const double a = pieceAlpha[i];
        double share; // this piece's part of `total`, divided by its own alpha where a > 0
        if (opaque)
            share = a >= 1.0 ? 1.0 / double(opaque) : 0.0;
        else if (U <= 0.0)
            share = 1.0; // every piece transparent: pure emission adds
        else if (a > 0.0)
            share = (-std::log1p(-a) / a) * total / U;
        else
            share = total / U;
        if (isMatte(pieceKind[i])) continue;
        for (int c = 0; c < nc; ++c)
            colorOut[c] += acc.T * pieceColor[i * std::size_t(nc) + std::size_t(c)] * share;
        acc.alpha += acc.T * (a > 0.0 ? a * share : 0.0);
        if (out) {
            for (int c = 0; c < nc; ++c)
                out->color[position[i] * std::size_t(nc) + std::size_t(c)] +=
                    acc.T * pieceColor[i * std::size_t(nc) + std::size_t(c)] * share;
            out->alpha[position[i]] += acc.T * (a > 0.0 ? a * share : 0.0);
        }
    }
    acc.T *= opaque ? 0.0 : keep;
}

double hardIntervalIntegrals(double S, const double* beta, int m, double* Jj) {
    double J0 = 0.0;
    std::fill(Jj, Jj + m, 0.0);
    if (m <= kMaxClosedFormDegree) {
        double I[kMaxClosedFormDegree + 2], poly[kMaxClosedFormDegree + 2];
        expMoments(S, m, I);
        productPoly(beta, m, -1, poly);
        for (int k = 0; k <= m; ++k) J0 += poly[k] * I[k];
        for (int j = 0; j < m; ++j) {
            productPoly(beta, m, j, poly);
            double s = 0.0;
            for (int k = 0; k < m; ++k) s += poly[k] * I[k];
            Jj[j] = s;
        }
        return J0;
    }
    // Many overlapping hard surfaces: composite Gauss-Legendre, enough panels that each sees a
    // smooth, slowly varying integrand.
    const int panels = 1 + (m + int(S)) / 8;
    for (int p = 0; p < panels; ++p)
        for (int g = 0; g < kGaussN; ++g) {
            const double t = (p + kGaussX[g]) / panels, w = kGaussW[g] / panels;
            const double e = std::exp(-S * t); // once a node, not once a surface
            double q = e;
            for (int j = 0; j < m; ++j) q *= 1.0 - beta[j] * t;
            J0 += w * q;
            for (int j = 0; j < m; ++j) {
                const double f = 1.0 - beta[j] * t;
                // q / f without dividing by a zero factor
                double qo;
                if (f > 1e-300)
                    qo = q / f;
                else {
                    qo = e;
                    for (int k = 0; k < m; ++k)
                        if (k != j) qo *= 1.0 - beta[k] * t;
                }
                Jj[j] += w * qo;
            }
        }
    return J0;
}

// The log of the integrand, -S t + sum log(1 - beta_j t), is concave, so the integrand lies below
// exp(-Lambda t) with Lambda = S + sum beta_j its decay rate at 0; J_j's integrand (one factor
// fewer) below exp(-(Lambda - 1) t). Beyond kTailFolds e-folds of that the rest of [0, 1] holds
// less than e^-44 (8e-20) of the unit the integrals are measured in.
constexpr double kTailFolds = 44.0;
// A panel of width h spans at most kPanelFolds e-folds: every derivative of the integrand is
// bounded by Lambda^k (a product of factors whose k-th derivatives are bounded by beta_j^k and
// S^k), so 16-point Gauss-Legendre errs by at most 3.2e-55 (Lambda h)^32 h < 2.5e-26 h.
constexpr double kPanelFolds = 8.0;

// 8-point Gauss-Legendre on [0, 1], for integrands of at most kSmallFolds e-folds: it errs by at
// most 1.7e-23 Lambda^16 <= 1.1e-18.
constexpr double kSmallFolds = 2.0;
const double kGauss8X[8] = {0.019855071751231912, 0.10166676129318664, 0.2372337950418355,
                            0.4082826787521751,   0.5917173212478248,  0.7627662049581645,
                            0.8983332387068134,   0.9801449282487681};
const double kGauss8W[8] = {0.050614268145188344, 0.11119051722668717, 0.15685332293894352,
                            0.18134189168918088,  0.18134189168918088, 0.15685332293894352,
                            0.11119051722668717,  0.050614268145188344};

QuadratureRule quadratureRule(double lambda) {
    if (lambda <= kSmallFolds) return {1, 8, 1.0, kGauss8X, kGauss8W};
    const double tEnd = lambda - 1.0 > kTailFolds ? kTailFolds / (lambda - 1.0) : 1.0;
    return {1 + int(lambda * tEnd / kPanelFolds), kGaussN, tEnd, kGaussX, kGaussW};
}

double hardIntervalQuadrature(double S, const double* beta, int m, double* Jj, int* nodes) {
    double lambda = S;
    for (int j = 0; j < m; ++j) lambda += beta[j];
    const QuadratureRule rule = quadratureRule(lambda);
    if (nodes) *nodes = rule.panels * rule.n;
    double J0 = 0.0;
    std::fill(Jj, Jj + m, 0.0);
    const double width = rule.tEnd / rule.panels;
    for (int p = 0; p < rule.panels; ++p)
        for (int g = 0; g < rule.n; ++g) {
            const double t = (p + rule.x[g]) * width, w = rule.w[g] * width;
            const double e = std::exp(-S * t);
            double q = e;
            for (int j = 0; j < m; ++j) q *= 1.0 - beta[j] * t;
            J0 += w * q;
            for (int j = 0; j < m; ++j) {
                const double f = 1.0 - beta[j] * t;
                double qo; // q / f without dividing by a zero factor
                if (f > 1e-300)
                    qo = q / f;
                else {
                    qo = e;
                    for (int k = 0; k < m; ++k)
                        if (k != j) qo *= 1.0 - beta[k] * t;
                }
                Jj[j] += w * qo;
            }
        }
    return J0;
}

} // namespace deep::detail
