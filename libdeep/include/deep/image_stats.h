// Summary figures of a deep image: sample counts, flags, masks, depth kinds and sample order,
// as exrdeepinfo prints them.
#pragma once

#include <deep/deep_image.h>
#include <deep/deep_state.h>
#include <deep/run_options.h>

#include <array>
#include <cstdint>

namespace deep {

struct ImageStats {
    // --- Counts ---
    std::uint64_t pixels = 0;            ///< data window area
    std::uint64_t samples = 0;           ///< total samples
    std::uint64_t pixelsWithSamples = 0; ///< pixels with at least one sample
    std::uint32_t maxSamplesPerPixel = 0;
    double meanSamplesPerPixel = 0.0;         ///< samples / pixels (0 for an empty window)
    double meanSamplesPerNonEmptyPixel = 0.0; ///< samples / pixelsWithSamples (0 when none)

    // --- Flags (a sample can be counted under several) ---
    bool hasMasks = false;          ///< image.hasMasks(): the mask and flag channels exist
    std::uint64_t hardSurface = 0;  ///< flag 0x01
    std::uint64_t volumetric = 0;   ///< without flag 0x01 (samples - hardSurface)
    std::uint64_t matte = 0;        ///< flag 0x02
    std::uint64_t additive = 0;     ///< flag 0x04
    std::uint64_t partialCount = 0; ///< a non-zero partial-coverage count (bits 0xFF00)
    std::uint64_t unknownFlags = 0; ///< any bit outside kFlagsKnown

    // --- Depth kinds (point + volume + badDepth == samples) ---
    std::uint64_t pointSamples = 0;  ///< zBack == zFront
    std::uint64_t volumeSamples = 0; ///< zBack > zFront
    std::uint64_t badDepth = 0;      ///< NaN depth or zBack < zFront

    /// Samples by number of mask bits set: maskCoverage[n] for n = 1..64 bits, and
    /// maskCoverage[0] for mask 0, the legacy "no subpixel information" sample (whole pixel).
    std::array<std::uint64_t, 65> maskCoverage{};
    std::uint64_t legacyMasks() const { return maskCoverage[0]; }
    std::uint64_t fullMasks() const { return maskCoverage[64]; }

    // --- Sample order ---
    StateReport measured;                 ///< what the samples are (measureState)
    DeepState claimed = DeepState::Messy; ///< what the image says: image.state()
};

/// Computes every figure of ImageStats. Multithreaded over pixels with oneTBB (`threads` 0 = all
/// cores); the result is the same for any thread count.
ImageStats computeStats(const DeepImage& image, const RunOptions& options = {});

} // namespace deep
