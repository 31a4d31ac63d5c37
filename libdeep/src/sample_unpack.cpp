#include "sample_unpack.h"

#include <cstring>

namespace deep::detail {

void unpackHalf(const unsigned char* src, std::size_t n, float* dst) {
    for (std::size_t k = 0; k < n; ++k) {
        std::uint16_t h;
        std::memcpy(&h, src + 2 * k, 2);
        const std::uint32_t bits = halfBitsToFloatBits(h);
        std::memcpy(dst + k, &bits, 4);
    }
}

void unpackHalfStrided(const unsigned char* src, std::size_t n, char* dst, std::size_t stride) {
    for (std::size_t k = 0; k < n; ++k) {
        std::uint16_t h;
        std::memcpy(&h, src + 2 * k, 2);
        const std::uint32_t bits = halfBitsToFloatBits(h);
        std::memcpy(dst + k * stride, &bits, 4);
    }
}

void unpackWordPair(const unsigned char* lo, const unsigned char* hi, std::size_t n,
                    std::uint64_t* dst) {
    for (std::size_t k = 0; k < n; ++k) {
        std::uint32_t a, b;
        std::memcpy(&a, lo + 4 * k, 4);
        std::memcpy(&b, hi + 4 * k, 4);
        dst[k] = std::uint64_t(a) | std::uint64_t(b) << 32;
    }
}

} // namespace deep::detail
