// Per-sample flag bits (the `deepmeta.flags` channel), compatible with OpenDCX 2.x.
#pragma once

#include <cstdint>

namespace deep {

using Flags = std::uint32_t;

constexpr Flags kFlagsNone = 0;          ///< legacy OpenEXR 2.0 sample: volumetric, log interpolation
constexpr Flags kFlagHardSurface = 0x01; ///< linear interpolation of alpha through [Z, ZBack]
constexpr Flags kFlagMatte = 0x02;       ///< holds out what is behind it, emits nothing
constexpr Flags kFlagAdditive = 0x04;    ///< fragment of a resampled surface; fragments sum
constexpr Flags kFlagPartialCountMask = 0xFF00; ///< partial subpixel-coverage count, weight = n/256
constexpr int kFlagPartialCountShift = 8;

/// Every bit that has a meaning; others are carried through untouched.
constexpr Flags kFlagsKnown = kFlagHardSurface | kFlagMatte | kFlagAdditive | kFlagPartialCountMask;

constexpr bool isHardSurface(Flags f) { return f & kFlagHardSurface; }
constexpr bool isVolumetric(Flags f) { return !(f & kFlagHardSurface); }
constexpr bool isMatte(Flags f) { return f & kFlagMatte; }
constexpr bool isAdditive(Flags f) { return f & kFlagAdditive; }

/// Partial subpixel-coverage count (0..255).
constexpr int partialCount(Flags f) { return int((f & kFlagPartialCountMask) >> kFlagPartialCountShift); }

/// Partial subpixel-coverage weight in [0, 1): count / 256.
constexpr float partialWeight(Flags f) { return partialCount(f) / 256.0f; }

constexpr Flags withPartialCount(Flags f, int count) {
    return (f & ~kFlagPartialCountMask) | (Flags(count & 0xFF) << kFlagPartialCountShift);
}

} // namespace deep
