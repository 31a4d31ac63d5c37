#include "composite_far_ramps.h"

#include <algorithm>

namespace deep::detail {
namespace {

// 1 / p for p = 1..kTerms.
struct Reciprocals {
    double of[FarRamps::kTerms + 1];
    constexpr Reciprocals() : of() {
        for (int p = 1; p <= FarRamps::kTerms; ++p) of[p] = 1.0 / p;
    }
};
constexpr Reciprocals kReciprocal;

} // namespace

void FarRamps::reset(double c, double r, int colours) {
    centre = c;
    radius = r;
    reach = 0.0;
    rows = 2 + colours;
    sums.assign(std::size_t(rows) * kTerms, 0.0);
    count = removed = 0;
}

void FarRamps::add(double distance, double alphaWeight, const double* colourWeight, double sign) {
    const double q = radius / distance;
    double term = 1.0;
    for (int p = 0; p < kTerms; ++p) {
        term *= q;
        sums[std::size_t(p)] += sign * term;
        sums[std::size_t(kTerms + p)] += sign * alphaWeight * term;
        for (int c = 2; c < rows; ++c)
            sums[std::size_t(c * kTerms + p)] += sign * colourWeight[c - 2] * term;
    }
    if (sign > 0.0)
        ++count;
    else {
        --count;
        ++removed;
    }
}

double FarRamps::logProduct(double y) const {
    double h = sums[kTerms - 1] * kReciprocal.of[kTerms];
    for (int p = kTerms - 1; p >= 1; --p) h = h * y + sums[std::size_t(p - 1)] * kReciprocal.of[p];
    return -h * y;
}

double FarRamps::rate(int row, double y) const {
    const double* s = &sums[std::size_t(row * kTerms)];
    double h = s[kTerms - 1];
    for (int p = kTerms - 2; p >= 0; --p) h = h * y + s[p];
    return h;
}

} // namespace deep::detail
