// log_transmittance.h: the very double of log1p(-clamp(alpha)) for every half in [0, 1], the
// floats next to them (not halves: the call), denormal halves and floats, signed zeros, 1 and
// values outside [0, 1]; absorbed() within its stated bound of -expm1.
#include "log_transmittance.h"

#include "sample_unpack.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

using deep::detail::logTransmittance;

namespace {

std::uint64_t bitsOf(double d) {
    std::uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    return b;
}

void expectExact(float alpha) {
    const double al = std::clamp(double(alpha), 0.0, 1.0);
    const double expected = al < 1.0 ? std::log1p(-al) : -HUGE_VAL;
    ASSERT_EQ(bitsOf(logTransmittance(alpha)), bitsOf(expected)) << alpha;
}

} // namespace

TEST(LogTransmittance, IsLog1pBitForBit) {
    for (std::uint32_t h = 0; h <= 0x3C00u; ++h) {
        const std::uint32_t bits = deep::detail::halfBitsToFloatBits(h);
        float f;
        std::memcpy(&f, &bits, sizeof f);
        expectExact(f);
        expectExact(std::nextafter(f, 0.0f));
        expectExact(std::nextafter(f, 2.0f));
    }
    for (const float f :
         {0.0f, -0.0f, 1.0f, 1.5f, -0.25f, 1e-30f, 0x1p-24f, 3 * 0x1p-25f, 0x1p-14f, 0.999f})
        expectExact(f);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int k = 0; k < 100000; ++k) expectExact(unit(rng));
}

TEST(LogTransmittance, AbsorbedIsWithinItsBoundOfExpm1) {
    using deep::detail::absorbed;
    // Inside [-1/2, 0]: the polynomial, within 5.3e-14 relative plus roundings; a sweep of the
    // interval, its ends and the tiny arguments where cancellation would show.
    double worst = 0.0;
    for (int k = 0; k <= 200000; ++k) {
        const double x = -0.5 * k / 200000.0;
        const double exact = -std::expm1(x);
        if (exact != 0.0) worst = std::max(worst, std::abs(absorbed(x) - exact) / exact);
    }
    for (const double x : {-1e-300, -1e-20, -1e-8, -0x1p-30, -0.25, -0.5})
        worst = std::max(worst, std::abs(absorbed(x) - -std::expm1(x)) / -std::expm1(x));
    EXPECT_LT(worst, 1e-13);
    EXPECT_GT(worst, 0.0); // the polynomial runs (it is not expm1 itself)
    // Zeros as -expm1 gives them; outside [-1/2, 0] expm1's very double.
    for (const double x : {0.0, -0.0, -0.5000001, -0.75, -3.0, -50.0, -HUGE_VAL, 0.25})
        EXPECT_EQ(bitsOf(absorbed(x)), bitsOf(-std::expm1(x))) << x;
}
