// Gauss-Legendre quadrature: n nodes and weights on [-1, 1], exact for polynomials of degree
// 2n - 1. Computed once (Newton on the Legendre recurrence, double precision).
#pragma once

#include <cmath>
#include <vector>

namespace render {

class GaussLegendre {
public:
    explicit GaussLegendre(int n) {
        nodes_.resize(std::size_t(n)), weights_.resize(std::size_t(n));
        for (int i = 0; i < n; ++i) {
            double x = std::cos(3.14159265358979323846 * (i + 0.75) / (n + 0.5)), dp = 1;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1, p1 = x; // P_0, P_1, then up to P_n
                for (int k = 2; k <= n; ++k) {
                    const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                    p0 = p1, p1 = p2;
                }
                if (n == 1) p1 = x, p0 = 1;
                dp = n * (x * p1 - p0) / (x * x - 1);
                const double dx = p1 / dp;
                x -= dx;
                if (std::abs(dx) < 1e-15) break;
            }
            nodes_[std::size_t(i)] = x;
            weights_[std::size_t(i)] = 2 / ((1 - x * x) * dp * dp);
        }
    }
    int size() const { return int(nodes_.size()); }
    double node(int i) const { return nodes_[std::size_t(i)]; }
    double weight(int i) const { return weights_[std::size_t(i)]; }

private:
    std::vector<double> nodes_, weights_;
};

} // namespace render
