// logTransmittance(alpha) = log1p(-alpha) of an alpha clamped to [0, 1] (-inf at 1), the same
// double as computing it, without the call where the alpha is a half value (every alpha read
// from a HALF channel): those come from a table of the 15,361 halves in [0, 1], made once.
// absorbed(x) = 1 - e^x for x <= 0, the alpha of a piece dx of a log sample (x = dx *
// log1p(-alpha)), within 1e-13 of -expm1(x) relative, cheaper where |x| <= 1/2. Internal to the
// library (the volume bins take one a candidate and one a cut piece).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace deep::detail {

/// log1p(-h) for the half bits h in [0, 0x3C00] (0x3C00 is 1: -inf).
const double* halfLogTransmittances();

inline double logTransmittance(float alpha) {
    const double al = std::clamp(double(alpha), 0.0, 1.0);
    if (!(al > 0.0 && al < 1.0))
        return al < 1.0 ? std::log1p(-al) : -HUGE_VAL; // zeros keep their sign
    std::uint32_t b;
    std::memcpy(&b, &alpha, sizeof b);
    std::uint32_t h;
    if (b >= 0x38800000u) { // 2^-14 and up: a normal half when the 13 low mantissa bits are 0
        if (b & 0x1FFFu) return std::log1p(-al);
        h = (b >> 13) - ((127u - 15u) << 10);
    } else { // below: a denormal half when it is a whole multiple of 2^-24
        const float m = alpha * 0x1p24f;
        h = std::uint32_t(m);
        if (float(h) != m) return std::log1p(-al);
    }
    return halfLogTransmittances()[h];
}

/// 1 - e^x: for -1/2 <= x <= 0 the Taylor polynomial of degree 12 (in Estrin's order), else
/// -expm1(x). Its remainder is at most |x|^13 / 13! and 1 - e^x >= 3/4 |x| there, so the
/// relative error is below |x|^12 / (0.75 * 13!) <= 5.3e-14, plus a few roundings.
inline double absorbed(double x) {
    if (!(x >= -0.5 && x <= 0.0)) return -std::expm1(x);
    // q(x) = sum of x^m / (m + 1)! for m = 0..11; 1 - e^x = -x q(x) up to the remainder.
    constexpr double a0 = 1.0, a1 = 1.0 / 2, a2 = 1.0 / 6, a3 = 1.0 / 24, a4 = 1.0 / 120,
                     a5 = 1.0 / 720, a6 = 1.0 / 5040, a7 = 1.0 / 40320, a8 = 1.0 / 362880,
                     a9 = 1.0 / 3628800, a10 = 1.0 / 39916800, a11 = 1.0 / 479001600;
    const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
    const double q = (a0 + a1 * x) + x2 * (a2 + a3 * x) +
                     x4 * ((a4 + a5 * x) + x2 * (a6 + a7 * x)) +
                     x8 * ((a8 + a9 * x) + x2 * (a10 + a11 * x));
    return -x * q;
}

} // namespace deep::detail
