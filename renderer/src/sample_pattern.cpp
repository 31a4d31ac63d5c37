#include "sample_pattern.h"

#include <deep/error.h>

#include <cmath>

namespace render {

std::uint32_t hash4(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    // Murmur-style mixing of each word into the state, then a final avalanche.
    std::uint32_t h = 0x9E3779B9u;
    for (std::uint32_t w : {a, b, c, d}) {
        w *= 0xCC9E2D51u;
        w = (w << 15) | (w >> 17);
        w *= 0x1B873593u;
        h ^= w;
        h = (h << 13) | (h >> 19);
        h = h * 5u + 0xE6546B64u;
    }
    h ^= h >> 16;
    h *= 0x85EBCA6Bu;
    h ^= h >> 13;
    h *= 0xC2B2AE35u;
    h ^= h >> 16;
    return h;
}

SamplePattern::SamplePattern(int raysPerPixel, std::uint32_t seed, double shutterOpen,
                             double shutterClose)
    : seed_(seed), open_(float(shutterOpen)), length_(float(shutterClose - shutterOpen)) {
    switch (raysPerPixel) {
    case 64:
        side_ = 8;
        break;
    case 16:
        side_ = 4;
        break;
    case 4:
        side_ = 2;
        break;
    case 1:
        side_ = 1;
        break;
    default:
        throw deep::Error("samples per pixel must be 1, 4, 16 or 64, not " +
                          std::to_string(raysPerPixel));
    }
    block_ = 8 / side_;
}

namespace {

// Concentric map of the unit square onto the unit disk (area preserving, keeps strata compact).
void squareToDisk(float u, float v, float& x, float& y) {
    const float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
    if (a == 0.0f && b == 0.0f) {
        x = y = 0.0f;
        return;
    }
    constexpr float kQuarterPi = 0.78539816339f;
    float r, phi;
    if (std::abs(a) > std::abs(b)) {
        r = a;
        phi = kQuarterPi * (b / a);
    } else {
        r = b;
        phi = 2.0f * kQuarterPi - kQuarterPi * (a / b);
    }
    x = r * std::cos(phi);
    y = r * std::sin(phi);
}

// A scrambled order of n strata (n a power of two): r -> (r * odd + offset) mod n.
std::uint32_t scramble(std::uint32_t r, std::uint32_t n, std::uint32_t h) {
    return (r * (2u * (h >> 16) + 1u) + (h & 0xFFFFu)) & (n - 1u);
}

} // namespace

CameraSample SamplePattern::sample(int px, int py, int ray) const {
    const std::uint32_t pixelHash = hash4(seed_, std::uint32_t(px), std::uint32_t(py), 0xA5A5u);
    return sample(px, py, ray, pixelHash, hash4(pixelHash, 7u, 0u, 0u), true);
}

void SamplePattern::pixel(int px, int py, bool lens, CameraSample* out) const {
    const std::uint32_t pixelHash = hash4(seed_, std::uint32_t(px), std::uint32_t(py), 0xA5A5u);
    const std::uint32_t lensHash = hash4(pixelHash, 7u, 0u, 0u);
    for (int r = 0; r < side_ * side_; ++r) out[r] = sample(px, py, r, pixelHash, lensHash, lens);
}

CameraSample SamplePattern::sample(int px, int py, int ray, std::uint32_t pixelHash,
                                   std::uint32_t lensHash, bool lens) const {
    const std::uint32_t n = std::uint32_t(side_ * side_);
    const std::uint32_t bx = std::uint32_t(ray % side_),
                        by = std::uint32_t(ray / side_); // by: bottom to top
    const std::uint32_t ux = std::uint32_t(px), uy = std::uint32_t(py), ur = std::uint32_t(ray);

    CameraSample s;
    s.x = float(px) + (float(bx) + unitFloat(hash4(seed_, ux, uy, ur * 8u + 1u))) / float(side_);
    s.y =
        float(py + 1) - (float(by) + unitFloat(hash4(seed_, ux, uy, ur * 8u + 2u))) / float(side_);

    // Time and lens strata form Latin squares over the ray blocks: every column and every row of
    // blocks meets every coarse stratum once, so an edge moving (or defocusing) across the pixel
    // is integrated as evenly as a still one. The per-pixel scrambles decorrelate neighbours.
    const std::uint32_t side = std::uint32_t(side_);
    const std::uint32_t coarse =
        (scramble(bx, side, pixelHash) + scramble(by, side, pixelHash * 31u + 7u)) & (side - 1u);
    const std::uint32_t timeStratum = coarse * side + scramble(by, side, pixelHash * 17u + 3u);
    s.time = open_ + length_ *
                         (float(timeStratum) + unitFloat(hash4(seed_, ux, uy, ur * 8u + 3u))) /
                         float(n);

    if (lens) {
        const std::uint32_t lensU =
            (scramble(bx, side, lensHash) + scramble(by, side, lensHash * 31u + 7u)) & (side - 1u);
        const std::uint32_t lensV =
            scramble(by, side, lensHash * 17u + 3u); // (lensU, lensV) unique per block
        const float lu =
            (float(lensU) + unitFloat(hash4(seed_, ux, uy, ur * 8u + 4u))) / float(side_);
        const float lv =
            (float(lensV) + unitFloat(hash4(seed_, ux, uy, ur * 8u + 5u))) / float(side_);
        squareToDisk(lu, lv, s.lensX, s.lensY);
    } else {
        s.lensX = s.lensY = 0.0f;
    }

    deep::Mask row = 0;
    for (int i = 0; i < block_; ++i) row |= deep::Mask(1) << (int(bx) * block_ + i);
    s.mask = 0;
    for (int j = 0; j < block_; ++j) s.mask |= row << (8 * (int(by) * block_ + j));
    return s;
}

} // namespace render
