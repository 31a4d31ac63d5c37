// Internal: the loops that move one line's run of a channel from a decoded OpenEXR chunk into
// libdeep's arrays. Written without per-sample branches so the compiler vectorises them; every
// bit is kept (HALF widened exactly as Imath's table does, NaN payloads included; UINT and FLOAT
// words copied raw).
#pragma once

#include <cstddef>
#include <cstdint>

namespace deep::detail {

/// The float bits of a half's bits, as imath_half_to_float gives them: zeros, denormals,
/// normals, infinities and NaNs (sign and payload kept).
inline std::uint32_t halfBitsToFloatBits(std::uint32_t h) {
    const std::uint32_t sign = (h & 0x8000u) << 16;
    const std::uint32_t em = h & 0x7fffu;
    // Normal: rebias the exponent by 127 - 15; infinity and NaN: exponent 255. Masks, not
    // branches, so that a loop of these vectorises.
    const std::uint32_t special = 0u - std::uint32_t(em >= 0x7c00u);
    const std::uint32_t tiny = 0u - std::uint32_t(em < 0x400u);
    const std::uint32_t bits = (em << 13) + ((127u - 15u) << 23) + (special & ((128u - 16u) << 23));
    // Zero and denormal: the mantissa times 2^-24, exact in float.
    const float small = float(std::int32_t(em)) * 0x1p-24f;
    std::uint32_t smallBits;
    __builtin_memcpy(&smallBits, &small, 4);
    return sign | (tiny & smallBits) | (~tiny & bits);
}

/// `n` little-endian halves from `src` as floats into `dst` (4 bytes apart).
void unpackHalf(const unsigned char* src, std::size_t n, float* dst);

/// The same, `stride` bytes apart in `dst`.
void unpackHalfStrided(const unsigned char* src, std::size_t n, char* dst, std::size_t stride);

/// Two runs of `n` 32-bit words (`lo` and `hi`) into `n` 64-bit words lo | hi << 32.
void unpackWordPair(const unsigned char* lo, const unsigned char* hi, std::size_t n,
                    std::uint64_t* dst);

} // namespace deep::detail
