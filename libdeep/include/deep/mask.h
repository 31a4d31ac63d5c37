// The 8x8 subpixel mask of a deep sample, kept as bits.
//
// Bit index = sy * 8 + sx, with sx = 0..7 left to right and sy = 0..7 bottom to top: bit 0 is the
// lower-left subpixel, bit 63 the upper-right, whatever the file's line order. A mask of 0 means
// "no subpixel information" (a legacy sample) and, like the full mask, covers the whole pixel.
// Masks meet floats only in the EXR layer (exr_io.cpp); never do arithmetic on them as numbers.
#pragma once

#include <cstdint>

namespace deep {

using Mask = std::uint64_t;

constexpr Mask kMaskEmpty = 0;
constexpr Mask kMaskFull = ~Mask(0);
constexpr int kSubpixelsPerSide = 8;
constexpr int kSubpixelCount = 64;

/// Bit index of subpixel (sx, sy), sy counted from the bottom of the pixel.
constexpr int subpixelIndex(int sx, int sy) { return sy * kSubpixelsPerSide + sx; }

/// Mask with only subpixel (sx, sy) set.
constexpr Mask subpixelBit(int sx, int sy) { return Mask(1) << subpixelIndex(sx, sy); }

/// True when the mask has subpixel (sx, sy) set. A mask of 0 has no bit set: use coversSubpixel()
/// for the question "does this sample cover that subpixel".
constexpr bool testSubpixel(Mask m, int sx, int sy) { return (m >> subpixelIndex(sx, sy)) & 1u; }

constexpr Mask setSubpixel(Mask m, int sx, int sy) { return m | subpixelBit(sx, sy); }
constexpr Mask clearSubpixel(Mask m, int sx, int sy) { return m & ~subpixelBit(sx, sy); }

/// Number of bits set (0..64). Without a popcount instruction (the portable x86-64 build) the
/// builtin is a library call, so the bit-parallel sum is inlined instead.
inline int bitCount(Mask m) {
#if defined(__POPCNT__) || !(defined(__x86_64__) || defined(__i386__))
    return __builtin_popcountll(m);
#else
    m -= (m >> 1) & 0x5555555555555555ULL;
    m = (m & 0x3333333333333333ULL) + ((m >> 2) & 0x3333333333333333ULL);
    m = (m + (m >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    return int((m * 0x0101010101010101ULL) >> 56);
#endif
}

/// True for the two masks that mean whole-pixel coverage: 0 (legacy) and all bits on.
constexpr bool coversWholePixel(Mask m) { return m == kMaskEmpty || m == kMaskFull; }

/// The mask as the set of subpixels it covers: 0 (legacy) becomes the full mask.
constexpr Mask effectiveMask(Mask m) { return m == kMaskEmpty ? kMaskFull : m; }

/// True when the sample covers subpixel index `bit` (a legacy mask covers all of them).
constexpr bool coversSubpixel(Mask m, int bit) { return (effectiveMask(m) >> bit) & 1u; }

/// Fraction of the pixel covered, in [0, 1]; a legacy mask covers 1.
inline float coverage(Mask m) { return m == kMaskEmpty ? 1.0f : bitCount(m) / 64.0f; }

/// Convenience masks used by tests, samples and the renderer.
constexpr Mask kMaskLeftHalf = 0x0F0F0F0F0F0F0F0FULL;   // sx 0..3
constexpr Mask kMaskRightHalf = 0xF0F0F0F0F0F0F0F0ULL;  // sx 4..7
constexpr Mask kMaskBottomHalf = 0x00000000FFFFFFFFULL; // sy 0..3
constexpr Mask kMaskTopHalf = 0xFFFFFFFF00000000ULL;    // sy 4..7

} // namespace deep
