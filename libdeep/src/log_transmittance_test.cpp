// log_transmittance.h: the very double of log1p(-clamp(alpha)) for every half in [0, 1], the
// floats next to them (not halves: the call), denormal halves and floats, signed zeros, 1 and
// values outside [0, 1].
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
