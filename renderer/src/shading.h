// What a surface point sends to the camera, in the channel layout of the deep output.
//
// This is the renderer's base shading: emission plus the material colour lit by a headlight
// (the camera as the light, two-sided), enough to tell surfaces apart and to compare the two
// visibility modes. Matte objects emit nothing and hold out (flag 0x02).
#pragma once

#include "scene.h"

#include <deep/channel.h>
#include <deep/sample_accumulator.h>

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace render {

/// Optional per-sample channels beyond R, G, B, A.
struct AovSet {
    bool id = false;       ///< "id" (UINT): the object's id
    bool normal = false;   ///< "N.x", "N.y", "N.z": world normal, premultiplied like colour
    bool position = false; ///< "P.x", "P.y", "P.z": world position, premultiplied like colour
};

/// Parses a comma-separated list of id, N, P (Error for anything else).
AovSet parseAovs(const std::string& list);

/// The deep output's channels and where each hit value goes.
struct OutputLayout {
    std::vector<deep::Channel> channels;
    deep::SampleLayout sampleLayout;
    int valueCount = 0; ///< values per hit: R, G, B, then N (3) and P (3) when requested
};

OutputLayout makeOutputLayout(const AovSet& aovs, bool halfColour);

struct ShadingPoint {
    glm::vec3 position;
    glm::vec3 normal;   ///< unit
    glm::vec3 toCamera; ///< unit, from the point towards the eye
    int object;
};

class Shader {
public:
    Shader(const Scene& scene, const AovSet& aovs) : scene_(scene), aovs_(aovs) {}
    /// Writes valueCount premultiplied values into `values` and returns the alpha.
    float shade(const ShadingPoint& p, float* values) const;

private:
    const Scene& scene_;
    AovSet aovs_;
};

} // namespace render
