#include "farm_status.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace deepfarm {
namespace {

using testing::TestFolder;
using testing::writeText;

TEST(FarmStatus, ReadStatus) {
    TestFolder dir;
    writeText(dir / "a.rc", "0 10.5 12.25 node1\n");
    TaskStatus s = readStatus(dir / "a.rc");
    EXPECT_TRUE(s.present);
    EXPECT_EQ(s.status, 0);
    EXPECT_DOUBLE_EQ(s.start, 10.5);
    EXPECT_DOUBLE_EQ(s.end, 12.25);
    EXPECT_EQ(s.host, "node1");
    writeText(dir / "b.rc", "137 1 2 n\n");
    EXPECT_EQ(readStatus(dir / "b.rc").status, 137);
    writeText(dir / "half.rc", "1 10.5");
    EXPECT_FALSE(readStatus(dir / "half.rc").present);
    EXPECT_FALSE(readStatus(dir / "none.rc").present);
    EXPECT_EQ(readStatus(dir / "a.rc").restarts, 0);
    writeText(dir / "requeued.rc", "0 1 2 node2 2\n");
    EXPECT_EQ(readStatus(dir / "requeued.rc").restarts, 2);
    writeText(dir / "a.run", "10.5 node1 1 77\n");
    const TaskStart start = readStart(dir / "a.run");
    EXPECT_TRUE(start.present);
    EXPECT_DOUBLE_EQ(start.start, 10.5);
    EXPECT_EQ(start.host, "node1");
    EXPECT_EQ(start.restarts, 1);
    EXPECT_FALSE(readStart(dir / "none.run").present);
}

TEST(FarmStatus, RequeuedStates) {
    for (const char* s : {"PENDING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED"})
        EXPECT_TRUE(isRequeuedState(s)) << s;
    for (const char* s : {"RUNNING", "FAILED", "NODE_FAIL", "COMPLETED", ""})
        EXPECT_FALSE(isRequeuedState(s)) << s;
}

TEST(FarmStatus, LastLineOfALog) {
    TestFolder dir;
    writeText(dir / "a.log", "reading\ndeeprender: boom\n  \n\n");
    EXPECT_EQ(lastLine(dir / "a.log"), "deeprender: boom");
    writeText(dir / "blank.log", "\n \t\n");
    EXPECT_EQ(lastLine(dir / "blank.log"), "");
    EXPECT_EQ(lastLine(dir / "none.log"), "");
}

TEST(FarmStatus, DescribeStatus) {
    EXPECT_EQ(describeStatus(1), "status 1");
    EXPECT_EQ(describeStatus(128), "status 128");
    EXPECT_EQ(describeStatus(137), "killed by signal 9");
    EXPECT_EQ(describeStatus(143), "killed by signal 15");
    EXPECT_EQ(describeStatus(160), "status 160");
}

// A job of `frames` frames of 10x6 pixels in 2x1 tiles, frames in one array "41" whose merges
// are 42, 43, ...
class Status : public ::testing::Test {
protected:
    Plan planOf(int frames, const std::string& mode) {
        Plan p;
        p.out = dir.path();
        p.mode = mode;
        p.columns = 2;
        int task = 0;
        for (int n = 1; n <= frames; ++n) {
            Frame f;
            f.number = n;
            f.label = frameLabel(n);
            f.tiles = splitFrame(10, 6, 2, 1);
            for (Tile& t : f.tiles) t.task = task++;
            if (mode == "slurm") {
                f.arrayJob = "41";
                f.mergeJob = std::to_string(41 + n);
            }
            p.frames.push_back(f);
        }
        return p;
    }
    void status(const std::string& name, int status, double seconds) {
        writeText(dir / "status/" + name + ".rc",
                  std::to_string(status) + " 100 " + std::to_string(100 + seconds) + " node1\n");
    }
    std::string at(const std::string& name) const { return dir / name; }
    TestFolder dir;
    JobStates unknown;
};

TEST_F(Status, DoneFrame) {
    const Plan p = planOf(1, "local");
    status("frame.0001.r0c0", 0, 1.0);
    status("frame.0001.r0c1", 0, 2.0);
    status("frame.0001.merge", 0, 0.25);
    const FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Done);
    EXPECT_TRUE(r.final);
    EXPECT_EQ(r.tilesDone, 2);
    EXPECT_EQ(r.tilesFailed, 0);
    EXPECT_DOUBLE_EQ(r.renderSeconds, 3.0);
    EXPECT_DOUBLE_EQ(r.mergeSeconds, 0.25);
    EXPECT_TRUE(r.problems.empty());
}

TEST_F(Status, FailedTileNamedWithTheReasonFromItsLog) {
    const Plan p = planOf(1, "local");
    status("frame.0001.r0c0", 0, 1.0);
    status("frame.0001.r0c1", 1, 1.0);
    writeText(at("logs/frame.0001.r0c1.log"),
              "reading\ndeeprender: s.json: mesh file not found\n\n");
    status("frame.0001.merge", 1, 0.1);
    const FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Failed);
    EXPECT_TRUE(r.final);
    EXPECT_EQ(r.tilesDone, 1);
    EXPECT_EQ(r.tilesFailed, 1);
    // The merge failed because of the tile: the tile is the problem, not the merge.
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0],
              "tile r0c1 (crop 5,0,9,5): status 1: deeprender: s.json: mesh file not "
              "found (log " +
                  at("logs/frame.0001.r0c1.log") + ")");
}

TEST_F(Status, KilledTileWithoutALog) {
    const Plan p = planOf(1, "local");
    status("frame.0001.r0c0", 137, 1.0);
    const FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Running); // the merge has not run
    EXPECT_FALSE(r.final);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0], "tile r0c0 (crop 0,0,4,5): killed by signal 9: no message (log " +
                                 at("logs/frame.0001.r0c0.log") + ")");
}

TEST_F(Status, FailedMergeWithItsReason) {
    const Plan p = planOf(1, "local");
    status("frame.0001.r0c0", 0, 1.0);
    status("frame.0001.r0c1", 0, 1.0);
    status("frame.0001.merge", 2, 0.1);
    writeText(at("logs/frame.0001.merge.log"), "exrdeepmerge: disk full\n");
    const FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Failed);
    EXPECT_TRUE(r.final);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0], "merge: status 2: exrdeepmerge: disk full (log " +
                                 at("logs/frame.0001.merge.log") + ")");
}

TEST_F(Status, MissingTileStatusLocally) {
    const Plan p = planOf(1, "local");
    FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Pending);
    EXPECT_FALSE(r.final);
    EXPECT_TRUE(r.problems.empty());

    status("frame.0001.r0c0", 0, 1.0);
    r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Running);
    EXPECT_TRUE(r.problems.empty());

    // Once the merge is over, a tile without a status has ended without writing one.
    status("frame.0001.merge", 1, 0.1);
    r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Failed);
    EXPECT_EQ(r.tilesFailed, 1);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0], "tile r0c1 (crop 5,0,9,5): ended without a status (the local run was "
                             "interrupted?; log " +
                                 at("logs/frame.0001.r0c1.log") + ")");
}

TEST_F(Status, SlurmStatesForTasksWithoutAStatus) {
    Plan p = planOf(2, "slurm");
    status("frame.0001.r0c0", 0, 1.0);
    JobStates jobs = parseJobStates("41_1 TIMEOUT\n41_2 RUNNING\n41_[3] PENDING\n42 PENDING\n"
                                    "43 PENDING\n");
    FrameReport r = frameReport(p, p.frames[0], jobs);
    EXPECT_EQ(r.state, FrameState::Running);
    EXPECT_FALSE(r.final);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0], "tile r0c1 (crop 5,0,9,5): ended without a status (Slurm: TIMEOUT; "
                             "log " +
                                 at("logs/frame.0001.r0c1.log") + ", " +
                                 at("logs/slurm.tiles.41_1.out") + ")");
    r = frameReport(p, p.frames[1], jobs);
    EXPECT_EQ(r.state, FrameState::Running); // task 2 runs, task 3 is pending
    EXPECT_TRUE(r.problems.empty());

    // Slurm no longer knows the tasks or the merge: all have ended, none wrote a status.
    jobs = parseJobStates("43 CANCELLED\n");
    r = frameReport(p, p.frames[1], jobs);
    EXPECT_EQ(r.state, FrameState::Failed);
    EXPECT_TRUE(r.final);
    EXPECT_EQ(r.tilesFailed, 2);
    ASSERT_EQ(r.problems.size(), 3u);
    EXPECT_EQ(r.problems[0], "tile r0c0 (crop 0,0,4,5): ended without a status (cancelled, out "
                             "of time or its node lost?; log " +
                                 at("logs/frame.0002.r0c0.log") + ", " +
                                 at("logs/slurm.tiles.41_2.out") + ")");
    EXPECT_EQ(r.problems[2], "merge job 43 ended CANCELLED without a status (log " +
                                 at("logs/slurm.merge.0002.43.out") + ")");
    r = frameReport(p, p.frames[0], jobs);
    EXPECT_EQ(r.problems.back(), "merge job 42 ended (no longer known to Slurm) without a status "
                                 "(log " +
                                     at("logs/slurm.merge.0001.42.out") + ")");

    // Without squeue's answer nothing is judged from Slurm: still pending.
    r = frameReport(p, p.frames[1], unknown);
    EXPECT_EQ(r.state, FrameState::Pending);
    EXPECT_TRUE(r.problems.empty());
}

TEST_F(Status, RequeuedTilesAreNotFailures) {
    Plan p = planOf(2, "slurm");
    // Frame 1: r0c0 started on node1 and is back in the queue; r0c1 was killed (no requeue).
    writeText(at("status/frame.0001.r0c0.run"), "100 node1 0 41\n");
    writeText(at("status/frame.0001.r0c1.run"), "100 node1 0 41\n");
    // Frame 2: r0c0 done after a requeue, r0c1 running again after one.
    writeText(at("status/frame.0002.r0c0.rc"), "0 100 101 node1 1\n");
    writeText(at("status/frame.0002.r0c1.run"), "105 node1 1 41\n");
    const JobStates jobs = parseJobStates("41_0 PENDING\n41_1 FAILED\n41_3 RUNNING\n"
                                          "42 PENDING\n43 PENDING\n");
    FrameReport r = frameReport(p, p.frames[0], jobs);
    EXPECT_EQ(r.state, FrameState::Running);
    EXPECT_EQ(r.tilesRequeued, 1);
    EXPECT_EQ(r.tilesFailed, 1);
    ASSERT_EQ(r.notes.size(), 1u);
    EXPECT_EQ(r.notes[0], "tile r0c0 (crop 0,0,4,5): requeued by Slurm (PENDING, restart 1; it had "
                          "started on node1)");
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0].substr(0, 64),
              "tile r0c1 (crop 5,0,9,5): ended without a status (Slurm: FAILED;");
    r = frameReport(p, p.frames[1], jobs);
    EXPECT_EQ(r.state, FrameState::Running);
    EXPECT_EQ(r.tilesRequeued, 2);
    EXPECT_TRUE(r.problems.empty());
    ASSERT_EQ(r.notes.size(), 1u);
    EXPECT_EQ(r.notes[0], "tile r0c1 (crop 5,0,9,5): running again after 1 requeue by Slurm");
    FarmReport report;
    report.frames = {frameReport(p, p.frames[0], jobs), r};
    report.unfinished = 2;
    EXPECT_EQ(formatReport(p, report),
              "frame 0001: running: 0 of 2 tiles done, 1 failed, 1 requeued\n"
              "  " +
                  report.frames[0].problems[0] + "\n  " + report.frames[0].notes[0] +
                  "\n"
                  "frame 0002: running: 1 of 2 tiles done, 2 requeued\n  " +
                  r.notes[0] +
                  "\n"
                  "0 of 2 frames done, 0 failed, 2 to finish\n");
    // Done after a requeue: counted in the done line.
    writeText(at("status/frame.0002.r0c1.rc"), "0 105 106 node1 1\n");
    status("frame.0002.merge", 0, 0.5);
    r = frameReport(p, p.frames[1], jobs);
    EXPECT_EQ(r.state, FrameState::Done);
    EXPECT_EQ(r.tilesRequeued, 2);
    report.frames[1] = r;
    EXPECT_NE(formatReport(p, report).find("frame 0002: done: " + at("frame.0002.exr") +
                                           " (2 tiles, 2 requeued, 1.00 s a tile, merge 0.50 s)"),
              std::string::npos);
}

TEST_F(Status, ReportTextExitStatusAndFailureLine) {
    const Plan p = planOf(3, "local");
    status("frame.0001.r0c0", 0, 1.0);
    status("frame.0001.r0c1", 0, 2.0);
    status("frame.0001.merge", 0, 0.25);
    status("frame.0002.r0c0", 1, 1.0);
    writeText(at("logs/frame.0002.r0c0.log"), "deeprender: boom\n");
    status("frame.0002.r0c1", 0, 1.0);
    status("frame.0002.merge", 1, 0.1);
    status("frame.0003.r0c0", 0, 1.0);
    const FarmReport r = farmReport(p);
    EXPECT_EQ(r.done, 1);
    EXPECT_EQ(r.failed, 1);
    EXPECT_EQ(r.unfinished, 1);
    EXPECT_FALSE(r.final());
    EXPECT_EQ(r.exitStatus(), 1);
    const std::string tile = "tile r0c0 (crop 0,0,4,5): status 1: deeprender: boom (log " +
                             at("logs/frame.0002.r0c0.log") + ")";
    EXPECT_EQ(formatReport(p, r), "frame 0001: done: " + at("frame.0001.exr") +
                                      " (2 tiles, 1.50 s a tile, merge 0.25 s)\n"
                                      "frame 0002: FAILED\n"
                                      "  " +
                                      tile +
                                      "\n"
                                      "frame 0003: running: 1 of 2 tiles done\n"
                                      "1 of 3 frames done, 1 failed, 1 to finish\n");
    EXPECT_EQ(failureLine(p, r), dir.path() + ": 1 of 3 frames failed; frame 0002: " + tile);

    status("frame.0002.r0c0", 0, 1.0);
    status("frame.0002.merge", 0, 0.1);
    const FarmReport unfinished = farmReport(p);
    EXPECT_EQ(unfinished.exitStatus(), 3);
    EXPECT_EQ(failureLine(p, unfinished), "");
    status("frame.0003.r0c1", 0, 1.0);
    status("frame.0003.merge", 0, 0.1);
    const FarmReport done = farmReport(p);
    EXPECT_TRUE(done.final());
    EXPECT_EQ(done.exitStatus(), 0);
    EXPECT_EQ(formatReport(p, done).substr(formatReport(p, done).rfind("3 of 3")),
              "3 of 3 frames done, 0 failed, 0 to finish\n");
}

TEST_F(Status, PendingFrameText) {
    const Plan p = planOf(1, "local");
    EXPECT_EQ(formatReport(p, farmReport(p)),
              "frame 0001: pending\n0 of 1 frames done, 0 failed, 1 to finish\n");
}

TEST_F(Status, SlurmAsksOnlyAboutFramesWithoutAMergeStatus) {
    testing::FakeSlurm slurm;
    slurm.squeueAnswer("41_2 RUNNING\n41_3 RUNNING\n43 PENDING\n", "", 0);
    const Plan p = planOf(2, "slurm");
    status("frame.0001.r0c0", 0, 1.0);
    status("frame.0001.r0c1", 0, 1.0);
    status("frame.0001.merge", 0, 0.5);
    const FarmReport r = farmReport(p);
    EXPECT_EQ(slurm.log(), "squeue [-h] [-t] [all] [-j] [41,43] [-o] [%i %T]\n");
    EXPECT_EQ(r.done, 1);
    EXPECT_EQ(r.unfinished, 1);
    EXPECT_EQ(r.frames[1].state, FrameState::Running);
}

TEST_F(Status, WaitForTheLastFrame) {
    const Plan p = planOf(1, "local");
    status("frame.0001.r0c0", 0, 1.0);
    std::thread finisher([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(700));
        status("frame.0001.r0c1", 0, 1.0);
        status("frame.0001.merge", 0, 0.5);
    });
    const auto start = std::chrono::steady_clock::now();
    const FarmReport r = waitFor(p, true);
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    finisher.join();
    EXPECT_TRUE(r.final());
    EXPECT_EQ(r.done, 1);
    EXPECT_GE(waited, 0.7);
    EXPECT_LT(waited, 10.0);
}

} // namespace
} // namespace deepfarm
