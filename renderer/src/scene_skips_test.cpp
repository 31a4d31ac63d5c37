// The work the renderer leaves out when a scene does not use it: AO where it multiplies nothing,
// the lighting of a matte (premultiplied by 0), media of zero density. The outputs stay those of
// the full computation.
#include "frame.h"
#include "scene_json.h"
#include "shading.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace render {
namespace {

Scene everything() {
    return loadScene(std::string(DEEP_SOURCE_DIR) + "/samples/scenes/everything.json");
}

bool needsAo(const Scene& scene, const AovSet& aovs = {}) {
    return Shader(scene, aovs, nullptr, ShadingOptions{}).needsAo();
}

TEST(SceneSkips, AoOnlyWhereItChangesTheOutput) {
    Scene s = everything(); // a spot light, an environment, AO enabled
    EXPECT_TRUE(needsAo(s));
    s.environment = Environment{}; // lights alone: AO multiplies nothing
    EXPECT_FALSE(needsAo(s));
    AovSet ao;
    ao.ao = true;
    EXPECT_TRUE(needsAo(s, ao)); // the ao AOV is written
    s.lights.clear();            // unlit: the headlight model's ambient uses AO
    EXPECT_TRUE(needsAo(s));
    s = everything();
    s.ambientOcclusion.enabled = false;
    EXPECT_FALSE(needsAo(s));
}

TEST(SceneSkips, MatteWritesZerosAndItsAlpha) {
    const Scene s = everything();
    int matte = -1, lit = -1;
    for (std::size_t i = 0; i < s.objects.size(); ++i) (s.objects[i].matte ? matte : lit) = int(i);
    ASSERT_GE(matte, 0);
    AovSet aovs = parseAovs("N,P,diffuse,specular,emission,albedo,ao");
    const Shader shader(s, aovs, nullptr, ShadingOptions{});
    const OutputLayout layout = makeOutputLayout(aovs, false);
    ShadingPoint p{glm::vec3(0.3f, 1.0f, 0.5f), glm::vec3(0, 0, 1), glm::vec3(0, 0, 1), matte};
    std::vector<float> values(std::size_t(layout.valueCount), 1.0f);
    EXPECT_EQ(shader.shade(p, values.data()),
              float(s.objects[std::size_t(matte)].material.opacity));
    for (std::size_t k = 0; k < values.size(); ++k) {
        EXPECT_EQ(values[k], 0.0f) << "value " << k;
        EXPECT_FALSE(std::signbit(values[k])) << "value " << k; // +0, as 0 x the full result
    }
    // The same point on a lit object is not black: the test sees the shading it skips.
    p.object = lit;
    shader.shade(p, values.data());
    EXPECT_GT(values[0] + values[1] + values[2], 0.0f);
}

TEST(SceneSkips, MediaOfZeroDensityBuildNoVolumeWork) {
    Scene s = everything();
    s.camera.width = 16, s.camera.height = 9;
    RenderOptions o;
    {
        const Frame fog(s, o, FrameUse::Deep);
        EXPECT_TRUE(fog.volumes.has_value());
        EXPECT_TRUE(fog.volumeGrid.has_value());
    }
    for (Medium& m : s.media) m.scattering = m.absorption = glm::dvec3(0);
    {
        const Frame none(s, o, FrameUse::Deep);
        EXPECT_FALSE(none.volumes.has_value());
        EXPECT_FALSE(none.volumeGrid.has_value());
    }
    // Still checked: a zero-density medium with a bad phase asymmetry is an error.
    s.media[0].g = 2;
    EXPECT_THROW(Frame(s, o, FrameUse::Deep), deep::Error);
    // One medium with density is enough for the work.
    s.media[0].g = 0;
    s.media.push_back(s.media[0]);
    s.media.back().scattering = glm::dvec3(0.1);
    EXPECT_TRUE(Frame(s, o, FrameUse::Deep).volumes.has_value());
}

} // namespace
} // namespace render
