// Test helper: a one-pixel deep image of media segments in front of opaque surfaces, every sample
// covering the whole pixel, and its flatten.
#pragma once

#include "volume.h"

#include <deep/deep_image.h>

#include <glm/glm.hpp>

#include <array>
#include <vector>

namespace render::testing {

struct OpaqueSurface {
    float depth = 0;
    glm::vec3 color{0}; ///< premultiplied (alpha 1)
};

/// Channels A, B, G, R (float), Z, ZBack, masks and flags: the segments (flags 0, their color and
/// alpha) and then the surfaces (hard-surface flag, alpha 1), all with the full mask.
deep::DeepImage onePixel(const std::vector<VolumeSegment>& segments,
                         const std::vector<OpaqueSurface>& surfaces);

/// R, G, B, A of the pixel flattened (no depth channels, one thread).
std::array<float, 4> flattenOnePixel(const deep::DeepImage& image);

} // namespace render::testing
