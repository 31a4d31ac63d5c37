#include "scene_json.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <cmath>

namespace render {
namespace {

std::string errorOf(const std::string& json) {
    try {
        parseScene(json, "s.json");
    } catch (const deep::Error& e) {
        return e.what();
    }
    return "";
}

TEST(SceneJson, DefaultsFillWhatAMinimalSceneOmits) {
    const Scene s = parseScene(R"({"objects": [{"type": "sphere"}]})", "s.json");
    EXPECT_EQ(s.camera.width, 640);
    EXPECT_EQ(s.camera.height, 360);
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].shape.kind, ShapeKind::Sphere);
    EXPECT_EQ(s.objects[0].id, 1u);
    EXPECT_FALSE(s.objects[0].matte);
    EXPECT_FALSE(s.objects[0].moving);
    EXPECT_DOUBLE_EQ(s.objects[0].material.opacity, 1.0);
}

TEST(SceneJson, FocalLengthAndFilmbackGiveTheFieldOfView) {
    const Scene s = parseScene(
        R"({"camera": {"focal_length": 18, "filmback": [36, 24]}, "objects": []})", "s.json");
    EXPECT_NEAR(s.camera.horizontalFovDegrees, 90.0, 1e-9); // 2 atan(36 / (2 * 18))
}

TEST(SceneJson, FstopGivesTheApertureRadiusInMetres) {
    const Scene s = parseScene(
        R"({"camera": {"focal_length": 50, "aperture": {"fstop": 2, "focus_distance": 3}}, "objects": []})",
        "s.json");
    EXPECT_NEAR(s.camera.apertureRadius, 0.0125, 1e-12); // 50 mm / 2 / 2
    EXPECT_DOUBLE_EQ(s.camera.focusDepth, 3.0);
}

TEST(SceneJson, TransformAppliesScaleThenRotateThenTranslate) {
    const Scene s = parseScene(
        R"({"objects": [{"type": "box", "transform": {"scale": 2, "rotate": [0, 0, 90], "translate": [1, 0, 0]}}]})",
        "s.json");
    const glm::dvec4 p = s.objects[0].openTransform * glm::dvec4(1, 0, 0, 1);
    EXPECT_NEAR(p.x, 1.0, 1e-12);
    EXPECT_NEAR(p.y, 2.0, 1e-12);
}

TEST(SceneJson, MotionMakesAMovingObject) {
    const Scene s = parseScene(
        R"({"objects": [{"type": "quad", "transform": {"translate": [0, 0, 0]}, "motion": {"translate": [1, 0, 0]}}]})",
        "s.json");
    EXPECT_TRUE(s.objects[0].moving);
    EXPECT_DOUBLE_EQ((s.objects[0].closeTransform * glm::dvec4(0, 0, 0, 1)).x, 1.0);
}

TEST(SceneJson, NamedMaterialsAreShared) {
    const Scene s = parseScene(
        R"({"materials": {"red": {"color": [1, 0, 0], "opacity": 0.5}}, "objects": [{"type": "disk", "material": "red"}]})",
        "s.json");
    EXPECT_DOUBLE_EQ(s.objects[0].material.color.x, 1.0);
    EXPECT_DOUBLE_EQ(s.objects[0].material.opacity, 0.5);
}

TEST(SceneJson, ErrorsNameTheFileAndTheFieldPath) {
    EXPECT_EQ(
        errorOf(
            R"({"objects": [{"type": "sphere"}, {"type": "box", "transform": {"scale": "big"}}]})"),
        "s.json: objects[1].transform.scale: expected a number or an array of 3 numbers");
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "sphere", "matreial": "x"}]})")
                  .rfind("s.json: objects[0].matreial: unknown field", 0),
              0u);
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "cone"}]})"),
              "s.json: objects[0].type: unknown type \"cone\" (expected sphere, box, quad, disk or "
              "mesh)");
    EXPECT_EQ(errorOf(R"({"camera": {"resolution": [0, 10]}, "objects": []})"),
              "s.json: camera.resolution[0]: value 0 out of range [1, 65536]");
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "sphere", "material": "nope"}]})"),
              "s.json: objects[0].material: no material named \"nope\" in \"materials\"");
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "sphere", "material": {"opacity": 2}}]})"),
              "s.json: objects[0].material.opacity: value 2 out of range [0, 1]");
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "mesh", "file": "missing.obj"}]})"),
              "s.json: objects[0].file: mesh file not found: missing.obj");
    EXPECT_EQ(errorOf(R"({"objects": [{"type": "quad", "radius": 1}]})"),
              "s.json: objects[0].radius: a quad has no radius");
    EXPECT_EQ(errorOf(R"({"camera": {"position": [0,0,0], "look_at": [0,0,0]}, "objects": []})"),
              "s.json: camera: position and look_at coincide");
    EXPECT_EQ(
        errorOf(R"({"camera": {"aperture": {"fstop": 2}}, "objects": []})"),
        "s.json: camera.aperture.fstop: fstop needs the camera's focal_length (or give radius)");
    EXPECT_EQ(errorOf(R"({})"), "s.json: (top level): a scene needs \"objects\"");
    EXPECT_EQ(errorOf("[1, 2"), errorOf("[1, 2")); // stable
    EXPECT_EQ(errorOf("{\"objects\": [}").rfind("s.json: not valid JSON: ", 0), 0u);
}

TEST(SceneJson, IndirectLightAndShEnvironmentAreOffUnlessAsked) {
    const Scene plain = parseScene(R"({"objects": []})", "s.json");
    EXPECT_FALSE(plain.indirect.enabled);
    EXPECT_FALSE(plain.environment.shDiffuse);
    const Scene s = parseScene(
        R"({"objects": [], "indirect": {"vpls": 64, "bounces": 2, "clamp": 0.25},
            "environment": {"color": [1, 1, 1], "diffuse": "sh"}})",
        "s.json");
    EXPECT_TRUE(s.indirect.enabled);
    EXPECT_EQ(s.indirect.vplPaths, 64);
    EXPECT_EQ(s.indirect.bounces, 2);
    EXPECT_DOUBLE_EQ(s.indirect.clampDistance, 0.25);
    EXPECT_TRUE(s.environment.shDiffuse);
    EXPECT_FALSE(parseScene(R"({"objects": [], "indirect": {"enabled": false}})", "s.json")
                     .indirect.enabled);
    EXPECT_EQ(errorOf(R"({"objects": [], "indirect": {"vpls": 0}})"),
              "s.json: indirect.vpls: value 0 out of range [1, 1048576]");
    EXPECT_EQ(errorOf(R"({"objects": [], "environment": {"diffuse": "ray"}})"),
              "s.json: environment.diffuse: expected \"map\" or \"sh\"");
}

TEST(SceneJson, LoadSceneReportsAMissingFile) {
    try {
        loadScene("/nonexistent/scene.json");
        FAIL() << "expected an error";
    } catch (const deep::Error& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/scene.json: cannot open the scene file");
    }
}

} // namespace
} // namespace render
