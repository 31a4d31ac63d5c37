#include "slurm.h"

#include "test_support.h"

#include <deep/error.h>

#include <gtest/gtest.h>

namespace deepfarm {
namespace {

using testing::errorOf;
using Args = std::vector<std::string>;

// `frames` frames of 2x2 tiles, tasks numbered on across frames.
Plan planOf(const std::string& out, int frames) {
    Plan p;
    p.out = out;
    p.columns = p.rows = 2;
    int task = 0;
    for (int n = 1; n <= frames; ++n) {
        Frame f;
        f.number = n;
        f.label = frameLabel(n);
        f.tiles = splitFrame(8, 8, 2, 2);
        for (Tile& t : f.tiles) t.task = task++;
        p.frames.push_back(f);
    }
    return p;
}

TEST(Slurm, MaxArraySizeFromTheConfig) {
    EXPECT_EQ(parseMaxArraySize("AccountingStorageType   = accounting_storage/none\n"
                                "MaxArraySize            = 5\n"
                                "MaxJobCount             = 10000\n"),
              5);
    EXPECT_EQ(parseMaxArraySize("MaxArraySize=40001"), 40001);
    EXPECT_EQ(parseMaxArraySize(""), 1001);
    EXPECT_EQ(parseMaxArraySize("MaxArraySize = 1\n"), 1001); // no array index above 0: unusable
    EXPECT_EQ(parseMaxArraySize("MaxArraySize = many\n"), 1001);
    EXPECT_EQ(parseMaxArraySize("MaxJobCount = 5\n"), 1001);
}

TEST(Slurm, SubmittedJobId) {
    EXPECT_EQ(submittedJobId({0, "12\n", ""}), "12");
    EXPECT_EQ(submittedJobId({0, "\n 345;cluster\n", ""}), "345");
    EXPECT_EQ(
        errorOf([] {
            submittedJobId(
                {1, "", "sbatch: error: Batch job submission failed: Invalid account\nmore\n"});
        }),
        "sbatch failed (status 1): sbatch: error: Batch job submission failed: Invalid "
        "account");
    EXPECT_EQ(errorOf([] {
                  submittedJobId({0, "Submitted batch job 12\n", ""});
              }),
              "sbatch failed: Submitted batch job 12");
    EXPECT_EQ(errorOf([] {
                  submittedJobId({-1, "", "sbatch: cannot run it: No such file"});
              }),
              "sbatch failed: sbatch: cannot run it: No such file");
    EXPECT_EQ(errorOf([] { submittedJobId({0, "", ""}); }), "sbatch failed: no message");
    EXPECT_EQ(errorOf([] {
                  submittedJobId({137, "", ""});
              }),
              "sbatch failed (status 137): no message");
}

TEST(Slurm, ResourceArgs) {
    SlurmOptions o;
    EXPECT_EQ(resourceArgs(o), (Args{"--cpus-per-task=1", "--mem=2G", "--time=01:00:00"}));
    o.cpusPerTask = 8;
    o.memory = "16G";
    o.time = "02:00:00";
    o.partition = "render";
    o.account = "show 1";
    o.sbatchArgs = {"--qos=high", "--nice=100"};
    EXPECT_EQ(resourceArgs(o),
              (Args{"--cpus-per-task=8", "--mem=16G", "--time=02:00:00", "--partition=render",
                    "--account=show 1", "--qos=high", "--nice=100"}));
}

TEST(Slurm, ArraysOfWholeFrames) {
    const Plan p = planOf("/o", 3);
    auto arrays = taskArrays(p, 1001);
    ASSERT_EQ(arrays.size(), 1u);
    EXPECT_EQ(arrays[0].first, 0u);
    EXPECT_EQ(arrays[0].last, 2u);
    EXPECT_EQ(arrays[0].tasks, 12u);
    EXPECT_EQ(arrays[0].offset, 0);

    arrays = taskArrays(p, 9); // two frames fit, not three
    ASSERT_EQ(arrays.size(), 2u);
    EXPECT_EQ(arrays[0].last, 1u);
    EXPECT_EQ(arrays[0].tasks, 8u);
    EXPECT_EQ(arrays[1].first, 2u);
    EXPECT_EQ(arrays[1].last, 2u);
    EXPECT_EQ(arrays[1].tasks, 4u);
    EXPECT_EQ(arrays[1].offset, 8);

    arrays = taskArrays(p, 4);
    ASSERT_EQ(arrays.size(), 3u);
    EXPECT_EQ(arrays[2].offset, 8);

    EXPECT_EQ(errorOf([&] { taskArrays(p, 3); }),
              "a frame has 4 tiles, more than the cluster's MaxArraySize 3: use a coarser --tiles "
              "grid");
}

TEST(Slurm, ArrayArgs) {
    const Plan p = planOf("/shared/out/my shot", 3);
    SlurmOptions o;
    o.partition = "render";
    EXPECT_EQ(
        arrayArgs(p, taskArrays(p, 9)[1], o),
        (Args{"--array=0-3", "--job-name=deepfarm.my shot.tiles", "--requeue",
              "--output=/shared/out/my shot/logs/slurm.tiles.%A_%a.out",
              "--chdir=/shared/out/my shot", "--cpus-per-task=1", "--mem=2G", "--time=01:00:00",
              "--partition=render", "/shared/out/my shot/scripts/tile.sh", "8"}));
    o.maxRunning = 3;
    EXPECT_EQ(arrayArgs(p, taskArrays(p, 1001)[0], o)[0], "--array=0-11%3");
}

TEST(Slurm, MergeArgsDependOnExactlyTheFramesTiles) {
    Plan p = planOf("/o/shot", 3);
    p.frames[1].arrayJob = "41";
    p.frames[2].arrayJob = "50";
    p.frames[2].arrayOffset = 8;
    SlurmOptions o;
    o.memory = "300M";
    o.sbatchArgs = {"--qos=high"};
    EXPECT_EQ(
        mergeArgs(p, p.frames[1], o),
        (Args{"--dependency=afterany:41_4:41_5:41_6:41_7", "--job-name=deepfarm.shot.merge.0002",
              "--requeue", "--output=/o/shot/logs/slurm.merge.0002.%j.out", "--chdir=/o/shot",
              "--cpus-per-task=1", "--mem=300M", "--time=01:00:00", "--qos=high",
              "/o/shot/scripts/merge.sh", "0002"}));
    EXPECT_EQ(mergeArgs(p, p.frames[2], o)[0], "--dependency=afterany:50_0:50_1:50_2:50_3");
}

TEST(Slurm, FinalStates) {
    for (const char* s : {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL",
                          "OUT_OF_MEMORY", "PREEMPTED", "BOOT_FAIL", "DEADLINE", "SPECIAL_EXIT"})
        EXPECT_TRUE(isFinalState(s)) << s;
    for (const char* s : {"PENDING", "RUNNING", "COMPLETING", "REQUEUED", "SUSPENDED", ""})
        EXPECT_FALSE(isFinalState(s)) << s;
}

TEST(Slurm, ParseJobStates) {
    const JobStates s = parseJobStates("41_0 COMPLETED\n41_1 RUNNING\n41_[2-7%2] PENDING\n"
                                       "42 PENDING\n");
    EXPECT_TRUE(s.known);
    EXPECT_EQ(s.state.size(), 4u);
    EXPECT_EQ(s.of("41_0"), "COMPLETED");
    EXPECT_EQ(s.of("41_1"), "RUNNING");
    EXPECT_EQ(s.of("41_pending"), "PENDING");
    EXPECT_EQ(s.of("42"), "PENDING");
    EXPECT_EQ(s.of("41_2"), "");
    EXPECT_EQ(s.of("41"), "");
    EXPECT_TRUE(parseJobStates("").state.empty());
}

class SlurmCommands : public ::testing::Test {
protected:
    testing::FakeSlurm slurm;
};

TEST_F(SlurmCommands, SubmitArraysThenDependentMerges) {
    Plan p = planOf("/o/job", 2);
    SlurmOptions o;
    submit(p, o); // MaxArraySize 5: one frame an array
    EXPECT_EQ(p.frames[0].arrayJob, "101");
    EXPECT_EQ(p.frames[0].arrayOffset, 0);
    EXPECT_EQ(p.frames[0].mergeJob, "102");
    EXPECT_EQ(p.frames[1].arrayJob, "103");
    EXPECT_EQ(p.frames[1].arrayOffset, 4);
    EXPECT_EQ(p.frames[1].mergeJob, "104");
    const std::string res = " [--cpus-per-task=1] [--mem=2G] [--time=01:00:00]";
    EXPECT_EQ(slurm.log(),
              "scontrol [show] [config]\n"
              "sbatch [--parsable] [--array=0-3] [--job-name=deepfarm.job.tiles] [--requeue] "
              "[--output=/o/job/logs/slurm.tiles.%A_%a.out] [--chdir=/o/job]" +
                  res +
                  " [/o/job/scripts/tile.sh] [0]\n"
                  "sbatch [--parsable] [--dependency=afterany:101_0:101_1:101_2:101_3] "
                  "[--job-name=deepfarm.job.merge.0001] [--requeue] "
                  "[--output=/o/job/logs/slurm.merge.0001.%j.out] [--chdir=/o/job]" +
                  res +
                  " [/o/job/scripts/merge.sh] [0001]\n"
                  "sbatch [--parsable] [--array=0-3] [--job-name=deepfarm.job.tiles] [--requeue] "
                  "[--output=/o/job/logs/slurm.tiles.%A_%a.out] [--chdir=/o/job]" +
                  res +
                  " [/o/job/scripts/tile.sh] [4]\n"
                  "sbatch [--parsable] [--dependency=afterany:103_0:103_1:103_2:103_3] "
                  "[--job-name=deepfarm.job.merge.0002] [--requeue] "
                  "[--output=/o/job/logs/slurm.merge.0002.%j.out] [--chdir=/o/job]" +
                  res + " [/o/job/scripts/merge.sh] [0002]\n");
}

TEST_F(SlurmCommands, FailedSbatchCancelsWhatWasSubmitted) {
    slurm.failAt(3);
    Plan p = planOf("/o/job", 2);
    EXPECT_EQ(errorOf([&] { submit(p, SlurmOptions{}); }),
              "sbatch failed (status 1): sbatch: error: Batch job submission failed: Invalid "
              "account");
    const std::string l = slurm.log();
    EXPECT_EQ(l.substr(l.rfind("scancel")), "scancel [101] [102]\n");
}

TEST_F(SlurmCommands, FrameLargerThanAnArraySubmitsNothing) {
    Plan p = planOf("/o/job", 1);
    p.frames[0].tiles = splitFrame(8, 8, 3, 2);
    EXPECT_EQ(errorOf([&] { submit(p, SlurmOptions{}); }),
              "a frame has 6 tiles, more than the cluster's MaxArraySize 5: use a coarser --tiles "
              "grid");
    EXPECT_EQ(slurm.log(), "scontrol [show] [config]\n");
}

TEST_F(SlurmCommands, QueryJobs) {
    slurm.squeueAnswer("41_0 COMPLETED\n41_[1-3] PENDING\n42 PENDING\n", "", 0);
    JobStates s = queryJobs({"41", "42"});
    EXPECT_EQ(slurm.log(), "squeue [-h] [-t] [all] [-j] [41,42] [-o] [%i %T]\n");
    EXPECT_TRUE(s.known);
    EXPECT_EQ(s.of("41_0"), "COMPLETED");
    EXPECT_EQ(s.of("41_pending"), "PENDING");
    EXPECT_EQ(s.of("42"), "PENDING");

    // None known any more: an answer, with no states.
    slurm.squeueAnswer("", "slurm_load_jobs error: Invalid job id specified\n", 1);
    s = queryJobs({"41"});
    EXPECT_TRUE(s.known);
    EXPECT_TRUE(s.state.empty());

    // The controller does not answer: unknown.
    slurm.squeueAnswer("", "slurm_load_jobs error: Unable to contact slurm controller\n", 1);
    EXPECT_FALSE(queryJobs({"41"}).known);
}

TEST_F(SlurmCommands, NothingToAskOrNoSqueue) {
    EXPECT_FALSE(queryJobs({}).known);
    EXPECT_EQ(slurm.log(), "");
    ::setenv("PATH", "/nonexistent", 1);
    EXPECT_FALSE(queryJobs({"41"}).known);
    EXPECT_EQ(maxArraySize(), 1001);
}

} // namespace
} // namespace deepfarm
