#include "farm_plan.h"

#include "test_support.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <filesystem>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::TestFolder;
using testing::writeText;

TEST(FarmPlan, FrameLabelsHaveAtLeastFourDigits) {
    EXPECT_EQ(frameLabel(0), "0000");
    EXPECT_EQ(frameLabel(7), "0007");
    EXPECT_EQ(frameLabel(1234), "1234");
    EXPECT_EQ(frameLabel(12345), "12345");
}

TEST(FarmPlan, OutputNames) {
    Frame f;
    f.label = "0012";
    Tile t;
    t.name = "r1c0";
    EXPECT_EQ(framePath(f), "frame.0012.exr");
    EXPECT_EQ(tileStem(f, t), "frame.0012.r1c0");
    EXPECT_EQ(tilePath(f, t), "tiles/frame.0012.r1c0.exr");
    EXPECT_EQ(tileLog(f, t), "logs/frame.0012.r1c0.log");
    EXPECT_EQ(tileStatus(f, t), "status/frame.0012.r1c0.rc");
    EXPECT_EQ(mergeLog(f), "logs/frame.0012.merge.log");
    EXPECT_EQ(mergeStatus(f), "status/frame.0012.merge.rc");
}

TEST(FarmPlan, AbsoluteFolder) {
    EXPECT_EQ(absoluteFolder("/a/b/../c/"), "/a/c");
    EXPECT_EQ(absoluteFolder("/a//b///"), "/a/b");
    EXPECT_EQ(absoluteFolder("/"), "/");
    EXPECT_EQ(absoluteFolder("x/y"), (std::filesystem::current_path() / "x/y").string());
}

TEST(FarmPlan, Resolution) {
    int w = 0, h = 0;
    parseResolution("96x54", w, h);
    EXPECT_EQ(w, 96);
    EXPECT_EQ(h, 54);
    for (const char* bad : {"96", "96x", "0x5", "5x0", "96x54x", "96*54", ""})
        EXPECT_EQ(errorOf([&] { parseResolution(bad, w, h); }),
                  "--resolution: expected WIDTHxHEIGHT, got \"" + std::string(bad) + "\"")
            << bad;
}

TEST(FarmPlan, SceneResolution) {
    TestFolder dir;
    int w = 0, h = 0;
    writeText(dir / "given.json", R"({"camera": {"resolution": [40, 24]}, "objects": []})");
    sceneResolution(dir / "given.json", w, h);
    EXPECT_EQ(w, 40);
    EXPECT_EQ(h, 24);
    // Comments are allowed, as deeprender allows them; no resolution is deeprender's 640x360.
    writeText(dir / "default.json", "// a scene\n{\"camera\": {\"fov\": 40}}");
    sceneResolution(dir / "default.json", w, h);
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 360);
    writeText(dir / "nocamera.json", "{}");
    w = h = 0;
    sceneResolution(dir / "nocamera.json", w, h);
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 360);

    writeText(dir / "bad.json", R"({"camera": {"resolution": [40, 0]}})");
    EXPECT_EQ(errorOf([&] { sceneResolution(dir / "bad.json", w, h); }),
              dir / "bad.json" + ": camera.resolution: expected two positive integers");
    writeText(dir / "float.json", R"({"camera": {"resolution": [40.5, 24]}})");
    EXPECT_EQ(errorOf([&] { sceneResolution(dir / "float.json", w, h); }),
              dir / "float.json" + ": camera.resolution: expected two positive integers");
    writeText(dir / "trunc.json", R"({"camera": )");
    EXPECT_EQ(errorOf([&] { sceneResolution(dir / "trunc.json", w, h); }),
              dir / "trunc.json" + ": not valid JSON");
    writeText(dir / "array.json", "[1, 2]");
    EXPECT_EQ(errorOf([&] { sceneResolution(dir / "array.json", w, h); }),
              dir / "array.json" + ": not valid JSON");
    EXPECT_EQ(errorOf([&] { sceneResolution(dir / "none.json", w, h); }),
              dir / "none.json" + ": cannot open the scene");
}

class MakePlan : public ::testing::Test {
protected:
    void SetUp() override {
        for (const char* name : {"shot.0001.json", "shot.0002.json", "shot.0003.json"})
            writeText(dir / name, R"({"camera": {"resolution": [10, 6]}})");
        writeText(dir / "big.json", R"({"camera": {"resolution": [97, 55]}})");
    }
    PlanRequest request(std::vector<std::string> scenes) const {
        PlanRequest r;
        r.scenes = std::move(scenes);
        r.out = dir / "out/";
        return r;
    }
    TestFolder dir;
};

TEST_F(MakePlan, PatternOverFrames) {
    PlanRequest r = request({dir / "shot.%04d.json"});
    r.frames = "2-3";
    const Plan p = makePlan(r);
    EXPECT_EQ(p.out, dir / "out");
    EXPECT_EQ(p.mode, "slurm");
    EXPECT_EQ(p.columns, 2);
    EXPECT_EQ(p.rows, 2);
    ASSERT_EQ(p.frames.size(), 2u);
    EXPECT_EQ(p.frames[0].number, 2);
    EXPECT_EQ(p.frames[0].label, "0002");
    EXPECT_EQ(p.frames[0].scene, dir / "shot.0002.json");
    EXPECT_EQ(p.frames[1].scene, dir / "shot.0003.json");
    EXPECT_EQ(p.frames[1].width, 10);
    EXPECT_EQ(p.frames[1].height, 6);
    // Tasks run on across frames.
    ASSERT_EQ(p.frames[1].tiles.size(), 4u);
    EXPECT_EQ(p.frames[0].tiles[0].task, 0);
    EXPECT_EQ(p.frames[0].tiles[3].task, 3);
    EXPECT_EQ(p.frames[1].tiles[0].task, 4);
    EXPECT_EQ(p.frames[1].tiles[3].task, 7);
    EXPECT_EQ(p.frames[1].tiles[3].crop(), "5,3,9,5");
    EXPECT_TRUE(p.frames[0].arrayJob.empty());
}

TEST_F(MakePlan, ListNumberedFromOneOrFromFrames) {
    PlanRequest r = request({dir / "shot.0003.json", dir / "big.json"});
    r.tiles = "3x2";
    r.local = true;
    Plan p = makePlan(r);
    EXPECT_EQ(p.mode, "local");
    ASSERT_EQ(p.frames.size(), 2u);
    EXPECT_EQ(p.frames[0].label, "0001");
    EXPECT_EQ(p.frames[1].label, "0002");
    EXPECT_EQ(p.frames[1].width, 97);
    EXPECT_EQ(p.frames[1].tiles[5].crop(), "64,27,96,54");
    EXPECT_EQ(p.frames[1].tiles[5].task, 11);

    r.frames = "101-102";
    p = makePlan(r);
    EXPECT_EQ(p.frames[0].number, 101);
    EXPECT_EQ(p.frames[1].label, "0102");
}

TEST_F(MakePlan, ResolutionForEveryFrame) {
    PlanRequest r = request({dir / "shot.0001.json", dir / "big.json"});
    r.resolution = "8x4";
    r.tiles = "1x1";
    const Plan p = makePlan(r);
    for (const Frame& f : p.frames) {
        EXPECT_EQ(f.width, 8);
        EXPECT_EQ(f.height, 4);
        EXPECT_EQ(f.tiles[0].crop(), "0,0,7,3");
    }
}

TEST_F(MakePlan, RelativeScenesBecomeAbsolute) {
    const auto here = std::filesystem::current_path();
    std::filesystem::current_path(dir.path());
    const Plan p = makePlan(request({"./shot.0001.json"}));
    std::filesystem::current_path(here);
    EXPECT_EQ(p.frames[0].scene, dir / "shot.0001.json");
}

TEST_F(MakePlan, Refusals) {
    PlanRequest r = request({dir / "shot.%04d.json"});
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              dir / "shot.%04d.json" + ": a scene pattern needs --frames FIRST-LAST");
    r.frames = "1-4";
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              dir / "shot.0004.json" + ": scene not found (frame 4)");
    r.frames = "1-x";
    EXPECT_EQ(errorOf([&] { makePlan(r); }), "--frames: expected FIRST-LAST or FRAME, got \"1-x\"");

    r = request({dir / "shot.0001.json", dir / "shot.%04d.json"});
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              dir / "shot.%04d.json" + ": a scene pattern must be the only scene given");
    r = request({dir / "shot.0001.json", dir / "shot.0002.json"});
    r.frames = "1-3";
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              "--frames 1-3 names 3 frames but 2 scene files are given");
    r = request({dir / "shot.0001.json"});
    r.tiles = "11x1";
    EXPECT_EQ(errorOf([&] { makePlan(r); }), "--tiles: a 11x1 grid does not fit a 10x6 frame");
    r.tiles = "2";
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              "--tiles: expected COLUMNSxROWS (1 to 256 each), got \"2\"");
    r = request({dir / "shot.0001.json"});
    r.resolution = "8";
    EXPECT_EQ(errorOf([&] { makePlan(r); }), "--resolution: expected WIDTHxHEIGHT, got \"8\"");

    writeText(dir / "tab\tname.json", "{}");
    r = request({dir / "tab\tname.json"});
    EXPECT_EQ(errorOf([&] { makePlan(r); }),
              dir / "tab\tname.json" + ": a scene path with a tab or newline cannot be farmed");
    r = request({dir.path()});
    EXPECT_EQ(errorOf([&] { makePlan(r); }), dir.path() + ": scene not found (frame 1)");
}

TEST_F(MakePlan, JsonRoundTrip) {
    PlanRequest r = request({dir / "shot.%04d.json"});
    r.frames = "1-2";
    r.tiles = "2x1";
    Plan p = makePlan(r);
    p.frames[0].arrayJob = p.frames[1].arrayJob = "41";
    p.frames[1].arrayOffset = 2;
    p.frames[0].mergeJob = "42";
    p.frames[1].mergeJob = "43";
    writeText(dir / "out/farm.json", planJson(p));

    const std::string text = readText(dir / "out/farm.json");
    EXPECT_EQ(text.substr(0, 14), "{\n \"deepfarm\":");
    EXPECT_NE(text.find(" \"out\": \"" + dir / "out" + "\",\n \"mode\": \"slurm\""),
              std::string::npos);
    EXPECT_EQ(text.back(), '\n');

    const Plan q = readPlan(dir / "out");
    EXPECT_EQ(q.out, dir / "out");
    EXPECT_EQ(q.mode, p.mode);
    EXPECT_EQ(q.columns, 2);
    EXPECT_EQ(q.rows, 1);
    ASSERT_EQ(q.frames.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(q.frames[i].number, p.frames[i].number);
        EXPECT_EQ(q.frames[i].label, p.frames[i].label);
        EXPECT_EQ(q.frames[i].scene, p.frames[i].scene);
        EXPECT_EQ(q.frames[i].width, 10);
        EXPECT_EQ(q.frames[i].height, 6);
        EXPECT_EQ(q.frames[i].arrayJob, "41");
        EXPECT_EQ(q.frames[i].arrayOffset, p.frames[i].arrayOffset);
        EXPECT_EQ(q.frames[i].mergeJob, p.frames[i].mergeJob);
        ASSERT_EQ(q.frames[i].tiles.size(), 2u);
        for (std::size_t t = 0; t < 2; ++t) {
            EXPECT_EQ(q.frames[i].tiles[t].name, p.frames[i].tiles[t].name);
            EXPECT_EQ(q.frames[i].tiles[t].crop(), p.frames[i].tiles[t].crop());
            EXPECT_EQ(q.frames[i].tiles[t].task, p.frames[i].tiles[t].task);
        }
    }
    // Read where the folder is now, not where it was submitted.
    std::filesystem::rename(dir / "out", dir / "moved");
    EXPECT_EQ(readPlan(dir / "moved").out, dir / "moved");
}

TEST(ReadPlan, MissingOrDamaged) {
    TestFolder dir;
    EXPECT_EQ(errorOf([&] { readPlan(dir.path()); }),
              dir.path() + ": no deepfarm job here (no farm.json)");
    writeText(dir / "farm.json", R"({"deepfarm": 1})");
    EXPECT_EQ(errorOf([&] { readPlan(dir.path()); }),
              dir / "farm.json" +
                  ": not a deepfarm job description: [json.exception.out_of_range.403] key "
                  "'out' not found");
    writeText(dir / "farm.json", "{\"deepfarm\": ");
    EXPECT_EQ(errorOf([&] {
                  readPlan(dir.path());
              }).rfind(dir / "farm.json" + ": not a deepfarm job description: ", 0),
              0u);
}

} // namespace
} // namespace deepfarm
