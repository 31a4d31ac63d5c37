// maskBits(m): bitCount (deep/mask.h) without the library call the portable build makes of the
// builtin (it has no popcount instruction), for the per-sample loops of the collapse: the
// bit-parallel sum, a few operations inline. Internal to the library.
#pragma once

#include <deep/mask.h>

namespace deep::detail {

inline int maskBits(Mask m) {
    m -= (m >> 1) & 0x5555555555555555ULL;
    m = (m & 0x3333333333333333ULL) + ((m >> 2) & 0x3333333333333333ULL);
    m = (m + (m >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    return int((m * 0x0101010101010101ULL) >> 56);
}

} // namespace deep::detail
