// logTransmittance(alpha) = log1p(-alpha) of an alpha clamped to [0, 1] (-inf at 1), the same
// double as computing it, without the call where the alpha is a half value (every alpha read
// from a HALF channel): those come from a table of the 15,361 halves in [0, 1], made once.
// Internal to the library (the volume bins take one a candidate).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace deep::detail {

/// log1p(-h) for the half bits h in [0, 0x3C00] (0x3C00 is 1: -inf).
const double* halfLogTransmittances();

/// logTransmittance(alpha) below with the table halfLogTransmittances() gave, for loops that
/// look it up once.
inline double logTransmittance(float alpha, const double* table) {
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
    return table[h];
}

inline double logTransmittance(float alpha) {
    return logTransmittance(alpha, halfLogTransmittances());
}

} // namespace deep::detail
