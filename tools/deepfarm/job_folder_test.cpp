#include "job_folder.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::TestFolder;
using testing::writeText;
namespace fs = std::filesystem;

Plan planIn(const std::string& out, const std::string& mode) {
    Plan p;
    p.out = out;
    p.mode = mode;
    Frame f;
    f.number = 1;
    f.label = "0001";
    f.tiles = splitFrame(4, 4, 1, 1);
    if (mode == "slurm") {
        f.arrayJob = "41";
        f.mergeJob = "42";
    }
    p.frames.push_back(f);
    return p;
}

// A finished job's files in OUT, with a file of the user's beside them.
void oldJob(const Plan& p) {
    savePlan(p);
    for (const char* f : {"tiles/frame.0001.r0c0.exr", "logs/frame.0001.r0c0.log",
                          "status/frame.0001.r0c0.rc", "scripts/tile.sh", "tasks.tsv", "notes.txt"})
        writeText(p.out + "/" + f, "x");
}

TEST(JobFolder, CreatesTheFolder) {
    TestFolder dir;
    prepareFolder(planIn(dir / "a/b", "local"), false);
    EXPECT_TRUE(fs::is_directory(dir / "a/b"));
    writeText(dir / "file", "");
    EXPECT_EQ(errorOf([&] {
                  prepareFolder(planIn(dir / "file/out", "local"), false);
              }).rfind(dir / "file/out: cannot create the folder: ", 0),
              0u);
}

TEST(JobFolder, SavePlanWritesFarmJson) {
    TestFolder dir;
    const Plan p = planIn(dir.path(), "slurm");
    savePlan(p);
    EXPECT_EQ(readText(dir / "farm.json"), planJson(p));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(JobFolder, AnExistingJobNeedsForce) {
    TestFolder dir;
    const Plan p = planIn(dir.path(), "local");
    oldJob(p);
    EXPECT_EQ(errorOf([&] { prepareFolder(p, false); }),
              dir.path() + ": already holds a deepfarm job (farm.json); --force replaces it");
    EXPECT_TRUE(fs::exists(dir / "tiles/frame.0001.r0c0.exr"));

    prepareFolder(p, true);
    for (const char* gone : {"tiles", "logs", "status", "scripts", "tasks.tsv"})
        EXPECT_FALSE(fs::exists(dir / gone)) << gone;
    EXPECT_TRUE(fs::exists(dir / "farm.json")); // kept until submit saves the new plan
    EXPECT_EQ(readText(dir / "notes.txt"), "x");
}

TEST(JobFolder, AnExistingFrameNeedsForce) {
    TestFolder dir;
    writeText(dir / "frame.0001.exr", "");
    const Plan p = planIn(dir.path(), "local");
    EXPECT_EQ(errorOf([&] { prepareFolder(p, false); }),
              dir / "frame.0001.exr" + ": already exists (use --force to overwrite it)");
    EXPECT_NO_THROW(prepareFolder(p, true));
}

TEST(JobFolder, NeverReplacesASlurmJobStillQueuedOrRunning) {
    testing::FakeSlurm slurm;
    TestFolder dir;
    const Plan p = planIn(dir.path(), "slurm");
    oldJob(p);
    slurm.squeueAnswer("41_0 RUNNING\n42 PENDING\n", "", 0);
    EXPECT_EQ(errorOf([&] { prepareFolder(p, true); }),
              dir.path() + ": jobs 41, 42 of the previous submission are still queued or "
                           "running; scancel them first");
    EXPECT_EQ(slurm.log(), "squeue [-h] [-t] [all] [-j] [41,42] [-o] [%i %T]\n");
    EXPECT_TRUE(fs::exists(dir / "tiles/frame.0001.r0c0.exr"));

    slurm.squeueAnswer("41_0 COMPLETED\n42 FAILED\n", "", 0);
    prepareFolder(p, true);
    EXPECT_FALSE(fs::exists(dir / "tiles"));
}

} // namespace
} // namespace deepfarm
