#include "sample_unpack.h"

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace deep::detail {
namespace {

std::uint32_t tableBits(std::uint16_t h) {
    const float f = imath_half_to_float(h);
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

TEST(SampleUnpack, EveryHalfWidensToImathsBits) {
    for (std::uint32_t h = 0; h < 0x10000u; ++h)
        ASSERT_EQ(halfBitsToFloatBits(h), tableBits(std::uint16_t(h))) << "half bits " << h;
    EXPECT_EQ(halfBitsToFloatBits(0x3c00u), 0x3f800000u); // 1
    EXPECT_EQ(halfBitsToFloatBits(0x0001u), 0x33800000u); // 2^-24, the smallest denormal
    EXPECT_EQ(halfBitsToFloatBits(0xfc00u), 0xff800000u); // -infinity
    EXPECT_EQ(halfBitsToFloatBits(0x7d01u), 0x7fa02000u); // a signalling NaN stays one
}

TEST(SampleUnpack, RunsOfEveryHalfAtBothStrides) {
    std::vector<std::uint16_t> src(0x10000);
    for (std::size_t h = 0; h < src.size(); ++h) src[h] = std::uint16_t(h * 40503u);
    const auto* bytes = reinterpret_cast<const unsigned char*>(src.data());
    std::vector<float> packed(src.size() + 1, -7.0f);
    unpackHalf(bytes, src.size() - 3, packed.data());
    std::vector<std::uint64_t> strided(src.size(), ~0ull);
    unpackHalfStrided(bytes, src.size(), reinterpret_cast<char*>(strided.data()) + 4, 8);
    for (std::size_t k = 0; k < src.size(); ++k) {
        std::uint32_t got;
        std::memcpy(&got, &packed[k], 4);
        if (k < src.size() - 3)
            ASSERT_EQ(got, tableBits(src[k])) << k;
        else
            ASSERT_EQ(packed[k], -7.0f) << "written past the run at " << k;
        ASSERT_EQ(std::uint32_t(strided[k] >> 32), tableBits(src[k])) << k;
        ASSERT_EQ(std::uint32_t(strided[k]), ~0u) << "the other half touched at " << k;
    }
}

TEST(SampleUnpack, WordPairsAssembleLowThenHigh) {
    const std::uint32_t lo[3] = {0x01234567u, 0xffffffffu, 0u};
    const std::uint32_t hi[3] = {0x89abcdefu, 0u, 0x80000001u};
    std::uint64_t out[4] = {0, 0, 0, 42};
    unpackWordPair(reinterpret_cast<const unsigned char*>(lo),
                   reinterpret_cast<const unsigned char*>(hi), 3, out);
    EXPECT_EQ(out[0], 0x89abcdef01234567ull);
    EXPECT_EQ(out[1], 0x00000000ffffffffull);
    EXPECT_EQ(out[2], 0x8000000100000000ull);
    EXPECT_EQ(out[3], 42u);
}

} // namespace
} // namespace deep::detail
