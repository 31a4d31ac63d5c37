// Where, when and through which part of the lens each camera sample of a pixel looks; shared by
// both visibility modes so that they sample the same scene function.
//
// With n x n rays a pixel (n = 8, 4, 2 or 1), ray r covers a block of (8/n) x (8/n) subpixels:
// its mask is that block, and its raster position is jittered inside it. Times and lens
// positions are stratified too (n*n strata each), decorrelated from position by a per-pixel
// scrambled order. Everything is a hash of (seed, pixel, ray), so a pixel's samples do not
// depend on the tile, the crop or the thread that renders it.
#pragma once

#include <deep/mask.h>

#include <cstdint>

namespace render {

struct CameraSample {
    float x, y;         ///< raster position
    float time;         ///< frame time in [shutter open, shutter close]
    float lensX, lensY; ///< point on the unit disk
    deep::Mask mask;    ///< subpixels this sample stands for
};

class SamplePattern {
public:
    /// raysPerPixel: 64, 16, 4 or 1 (Error otherwise).
    SamplePattern(int raysPerPixel, std::uint32_t seed, double shutterOpen, double shutterClose);

    int raysPerPixel() const { return side_ * side_; }
    int raysPerSide() const { return side_; }
    CameraSample sample(int px, int py, int ray) const;
    /// Every sample of pixel (px, py) into out[0, raysPerPixel()): sample(px, py, r) for each r,
    /// with the pixel's hashes made once; without `lens`, lensX = lensY = 0 (for a pinhole,
    /// where the lens point changes nothing).
    void pixel(int px, int py, bool lens, CameraSample* out) const;

private:
    CameraSample sample(int px, int py, int ray, std::uint32_t pixelHash, std::uint32_t lensHash,
                        bool lens) const;

    int side_;
    int block_; // subpixels per side of a ray's block
    std::uint32_t seed_;
    float open_, length_;
};

/// A 32-bit hash of four words (good avalanche; used for all jitter).
std::uint32_t hash4(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d);

/// [0, 1) from 24 bits of a hash.
inline float unitFloat(std::uint32_t h) {
    return float(h >> 8) * (1.0f / 16777216.0f);
}

} // namespace render
