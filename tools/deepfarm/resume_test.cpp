#include "resume.h"

#include "farm_status.h"
#include "local_runner.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <sstream>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::submittedPlan;
using testing::TestFolder;
using testing::writeText;
using Args = std::vector<std::string>;

// `frames` frames of 2x1 tiles in a Slurm job: array 41, merges 42, 43, ...
class Resume : public ::testing::Test {
protected:
    Plan planOf(int frames) { return submittedPlan(dir.path(), frames, 10, 6, 2, 1); }
    void status(const std::string& name, int status) {
        writeText(dir / "status/" + name + ".rc", std::to_string(status) + " 100 101 node1\n");
    }
    // Frame N with both tiles and its merge done.
    void done(int n) {
        const std::string f = "frame." + frameLabel(n);
        status(f + ".r0c0", 0);
        status(f + ".r0c1", 0);
        status(f + ".merge", 0);
    }
    TestFolder dir;
};

TEST_F(Resume, WorkIsTheTilesWithoutStatusZeroAndTheirFrames) {
    const Plan p = planOf(4);
    done(1);
    status("frame.0002.r0c0", 0); // frame 2: r0c1 failed
    status("frame.0002.r0c1", 1);
    status("frame.0002.merge", 1);
    status("frame.0003.r0c0", 0); // frame 3: r0c1 has no status, no merge status
    status("frame.0004.r0c0", 0); // frame 4: tiles done, the merge failed alone
    status("frame.0004.r0c1", 0);
    status("frame.0004.merge", 137);
    const ResumeWork w = resumeWork(p);
    EXPECT_EQ(w.tiles, (std::vector<std::pair<std::size_t, std::size_t>>{{1, 1}, {2, 1}}));
    EXPECT_EQ(w.frames, (std::vector<std::size_t>{1, 2, 3}));
    EXPECT_EQ(describeResume(p, w), "resume would render 2 tiles again (frame 0002: r0c1; frame "
                                    "0003: r0c1) and merge 3 frames (0002, 0003, 0004)");
}

TEST_F(Resume, NothingToDo) {
    const Plan p = planOf(2);
    done(1);
    done(2);
    const ResumeWork w = resumeWork(p);
    EXPECT_TRUE(w.empty());
    EXPECT_EQ(describeResume(p, w), "resume: nothing to do, every frame is done");
}

TEST_F(Resume, OnlyAMergeAndOneTile) {
    const Plan p = planOf(2);
    done(1);
    status("frame.0001.merge", 1);
    status("frame.0002.r0c1", 0);
    status("frame.0002.merge", 1);
    EXPECT_EQ(
        describeResume(p, resumeWork(p)),
        "resume would render 1 tile again (frame 0002: r0c0) and merge 2 frames (0001, 0002)");
    done(2);
    status("frame.0001.merge", 1);
    EXPECT_EQ(describeResume(p, resumeWork(p)),
              "resume would render 0 tiles again and merge 1 frame (0001)");
}

TEST_F(Resume, ClearRemovesOnlyTheWorksStatusFiles) {
    const Plan p = planOf(2);
    done(1);
    status("frame.0002.r0c0", 0);
    status("frame.0002.r0c1", 2);
    status("frame.0002.merge", 1);
    clearForResume(p, resumeWork(p));
    EXPECT_TRUE(readStatus(dir / "status/frame.0001.merge.rc").present);
    EXPECT_TRUE(readStatus(dir / "status/frame.0002.r0c0.rc").present);
    EXPECT_FALSE(readStatus(dir / "status/frame.0002.r0c1.rc").present);
    EXPECT_FALSE(readStatus(dir / "status/frame.0002.merge.rc").present);
}

TEST_F(Resume, PlanKeepsResubmittedTilesAndResources) {
    Plan p = planOf(2);
    p.frames[1].tiles[1].arrayJob = "77";
    p.frames[1].tiles[1].arrayIndex = 3;
    p.resources.cpusPerTask = 4;
    p.resources.memory = "300M";
    p.resources.partition = "render";
    p.resources.maxRunning = 2;
    p.resources.sbatchArgs = {"--qos=high"};
    p.resumes = 1;
    writeText(dir / "farm.json", planJson(p));
    const Plan q = readPlan(dir.path());
    EXPECT_EQ(taskIdOf(q.frames[1], q.frames[1].tiles[0]), "41_2");
    EXPECT_EQ(taskIdOf(q.frames[1], q.frames[1].tiles[1]), "77_3");
    EXPECT_EQ(arrayJobOf(q.frames[1], q.frames[1].tiles[1]), "77");
    EXPECT_EQ(q.resources.cpusPerTask, 4);
    EXPECT_EQ(q.resources.memory, "300M");
    EXPECT_EQ(q.resources.partition, "render");
    EXPECT_EQ(q.resources.maxRunning, 2);
    EXPECT_EQ(q.resources.sbatchArgs, Args{"--qos=high"});
    EXPECT_EQ(q.resumes, 1);
    EXPECT_EQ(planJson(q), planJson(p));
}

TEST_F(Resume, StatusAsksAboutAndReadsTheResubmittedArray) {
    testing::FakeSlurm slurm;
    Plan p = planOf(2);
    done(1);
    p.frames[1].tiles[1].arrayJob = "77";
    p.frames[1].tiles[1].arrayIndex = 0;
    p.frames[1].mergeJob = "78";
    status("frame.0002.r0c0", 0);
    slurm.squeueAnswer("77_0 RUNNING\n78 PENDING\n", "", 0);
    const FarmReport r = farmReport(p);
    EXPECT_EQ(slurm.log(), "squeue [-h] [-t] [all] [-j] [41,77,78] [-o] [%i %T]\n");
    EXPECT_EQ(r.unfinished, 1);
    EXPECT_EQ(r.frames[1].state, FrameState::Running);
    slurm.squeueAnswer("77_0 TIMEOUT\n78 COMPLETED\n", "", 0);
    const FrameReport f = frameReport(p, p.frames[1], queryJobs({"77", "78"}));
    ASSERT_EQ(f.problems.size(), 2u);
    EXPECT_EQ(f.problems[0].substr(0, 61),
              "tile r0c1 (crop 5,0,9,5): ended without a status (Slurm: TIME");
    EXPECT_NE(f.problems[0].find("logs/slurm.tiles.77_0.out"), std::string::npos);
}

TEST_F(Resume, ActiveJobsRefuseAResume) {
    testing::FakeSlurm slurm;
    Plan p = planOf(2);
    p.frames[1].tiles[0].arrayJob = "77";
    slurm.squeueAnswer("41_0 COMPLETED\n77_0 RUNNING\n43 PENDING\n", "", 0);
    EXPECT_EQ(activeJobs(p), (Args{"43", "77"}));
    EXPECT_EQ(slurm.log(), "squeue [-h] [-t] [all] [-j] [41,42,77,43] [-o] [%i %T]\n");
    slurm.squeueAnswer("41_0 COMPLETED\n77_0 FAILED\n", "", 0);
    EXPECT_TRUE(activeJobs(p).empty());
    p.mode = "local";
    EXPECT_TRUE(activeJobs(p).empty());
}

TEST_F(Resume, SubmitsTheTilesFromAListInArraysOfWholeFrames) {
    testing::FakeSlurm slurm; // sbatch ids 101, 102, ...
    Plan p = planOf(4);
    // Frame 1: both tiles; frame 2: r0c1; frame 3: both; frame 4: its merge alone.
    const ResumeWork w{{{0, 0}, {0, 1}, {1, 1}, {2, 0}, {2, 1}}, {0, 1, 2, 3}, {}};
    SlurmOptions o;
    o.memory = "300M";
    o.maxRunning = 2;
    submitResume(p, w, o, 2, 3); // at most 3 tasks an array: frames 1-2, then frame 3
    EXPECT_EQ(readText(dir / "resume/round.2.tasks"), "0\n1\n3\n4\n5\n");
    EXPECT_EQ(taskIdOf(p.frames[0], p.frames[0].tiles[1]), "101_1");
    EXPECT_EQ(taskIdOf(p.frames[1], p.frames[1].tiles[0]), "41_2"); // not resubmitted
    EXPECT_EQ(taskIdOf(p.frames[1], p.frames[1].tiles[1]), "101_2");
    EXPECT_EQ(taskIdOf(p.frames[2], p.frames[2].tiles[0]), "102_0");
    EXPECT_EQ(taskIdOf(p.frames[2], p.frames[2].tiles[1]), "102_1");
    EXPECT_EQ(p.frames[0].mergeJob, "103");
    EXPECT_EQ(p.frames[3].mergeJob, "106");
    const std::string out = dir.path(), res = " [--cpus-per-task=1] [--mem=300M] [--time=01:00:00]";
    const std::string job = "deepfarm." + std::filesystem::path(out).filename().string();
    auto array = [&](const std::string& range, const std::string& offset) {
        return "sbatch [--parsable] [--array=" + range + "%2] [--job-name=" + job +
               ".tiles] [--requeue] [--output=" + out +
               "/logs/slurm.tiles.%A_%a.out] [--chdir=" + out + "]" + res + " [" + out +
               "/scripts/tile.sh] [--list] [" + out + "/resume/round.2.tasks] [" + offset + "]\n";
    };
    auto merge = [&](const std::string& dependency, const std::string& label) {
        return "sbatch [--parsable] " + dependency + "[--job-name=" + job + ".merge." + label +
               "] [--requeue] [--output=" + out + "/logs/slurm.merge." + label +
               ".%j.out] [--chdir=" + out + "]" + res + " [" + out + "/scripts/merge.sh] [" +
               label + "]\n";
    };
    EXPECT_EQ(slurm.log(), array("0-2", "0") + array("0-1", "3") +
                               merge("[--dependency=afterany:101_0:101_1] ", "0001") +
                               merge("[--dependency=afterany:101_2] ", "0002") +
                               merge("[--dependency=afterany:102_0:102_1] ", "0003") +
                               merge("", "0004"));
}

TEST_F(Resume, FailedSbatchCancelsTheResubmission) {
    testing::FakeSlurm slurm;
    slurm.failAt(2);
    Plan p = planOf(2);
    EXPECT_EQ(errorOf([&] {
                  submitResume(p, ResumeWork{{{1, 0}}, {1}, {}}, SlurmOptions{}, 1, 5);
              }),
              "sbatch failed (status 1): sbatch: error: Batch job submission failed: Invalid "
              "account");
    const std::string l = slurm.log();
    EXPECT_EQ(l.substr(l.rfind("scancel")), "scancel [101]\n");
}

TEST_F(Resume, LocalRunsOnlyTheWork) {
    Plan p = planOf(3);
    p.mode = "local";
    const std::string order = "'" + dir / "order.txt" + "'";
    for (const char* script : {"tile", "merge"})
        testing::writeScript(dir / "scripts/" + script + ".sh",
                             "echo \"" + std::string(script) + " $1\" >> " + order + "\n");
    std::filesystem::create_directories(dir / "logs");
    // Frame 1's tile r0c1 and frame 3's merge alone.
    runLocally(p, ResumeWork{{{0, 1}}, {0, 2}, {}}, 1, 1, true);
    EXPECT_EQ(readText(dir / "order.txt"), "merge 0003\ntile 1\nmerge 0001\n");
}

} // namespace
} // namespace deepfarm
