#include "job_scripts.h"

#include "farm_status.h"
#include "processes.h"
#include "test_support.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <sys/stat.h>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::TestFolder;
using testing::writeScript;
using testing::writeText;
namespace fs = std::filesystem;

bool hasLine(const std::string& text, const std::string& line) {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);)
        if (l == line) return true;
    return false;
}

// Two frames of a 10x6 image in 2x1 tiles, the second frame's scene "broken".
Plan twoFrames(const std::string& out) {
    Plan p;
    p.out = out;
    p.mode = "local";
    p.columns = 2;
    int task = 0;
    for (int n : {1, 2}) {
        Frame f;
        f.number = n;
        f.label = frameLabel(n);
        f.scene = out + (n == 1 ? "/scenes/shot one.json" : "/scenes/broken.json");
        f.width = 10;
        f.height = 6;
        f.tiles = splitFrame(10, 6, 2, 1);
        for (Tile& t : f.tiles) t.task = task++;
        p.frames.push_back(f);
    }
    return p;
}

TEST(JobScripts, ShellQuote) {
    EXPECT_EQ(shellQuote("plain"), "'plain'");
    EXPECT_EQ(shellQuote("a b"), "'a b'");
    EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
    EXPECT_EQ(shellQuote("$HOME \"x\""), "'$HOME \"x\"'");
    EXPECT_EQ(shellQuote(""), "''");
}

TEST(JobScripts, SubstituteEveryKeyOnce) {
    EXPECT_EQ(substitute("@A@ and @A@", "@A@", "x"), "x and x");
    // A value holding the key is not substituted again.
    EXPECT_EQ(substitute("@A@ @A@", "@A@", "[@A@]"), "[@A@] [@A@]");
    EXPECT_EQ(substitute("none", "@A@", "x"), "none");
}

TEST(JobScripts, TasksTable) {
    const Plan p = twoFrames("/o");
    EXPECT_EQ(tasksTable(p), "0001\tr0c0\t0,0,4,5\t/o/scenes/shot one.json\n"
                             "0001\tr0c1\t5,0,9,5\t/o/scenes/shot one.json\n"
                             "0002\tr0c0\t0,0,4,5\t/o/scenes/broken.json\n"
                             "0002\tr0c1\t5,0,9,5\t/o/scenes/broken.json\n");
}

TEST(JobScripts, TileScriptQuotesPathsAndRenderArgs) {
    const Plan p = twoFrames("/farm/it's a job");
    Pipeline pipe;
    pipe.binDir = "/opt/deep tools";
    pipe.renderArgs = {"--samples", "16", "--aov", "id,N"};
    const std::string s = tileScript(p, pipe);
    EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
    EXPECT_TRUE(hasLine(s, "farm='/farm/it'\\''s a job'"));
    EXPECT_TRUE(hasLine(s, "bin='/opt/deep tools'"));
    EXPECT_TRUE(hasLine(s, "\"$bin/deeprender\" \"$scene\" -o \"$farm/tiles/$name.exr\" --crop "
                           "\"$crop\" --threads \"$threads\" \\"));
    EXPECT_TRUE(hasLine(s, "  --quiet --force '--samples' '16' '--aov' 'id,N' 2> "
                           "\"$farm/logs/$name.log\""));
    // Slurm's array task index, offset by the script's argument.
    EXPECT_TRUE(hasLine(s, "else task=$(( $1 + ${SLURM_ARRAY_TASK_ID:?not a Slurm array task} )) "
                           "threads=${SLURM_CPUS_PER_TASK:-1}"));
    EXPECT_EQ(s.find('@'), std::string::npos);

    pipe.renderArgs.clear();
    EXPECT_TRUE(hasLine(tileScript(p, pipe), "  --quiet --force 2> \"$farm/logs/$name.log\""));
}

TEST(JobScripts, MergeScriptFinishingSteps) {
    const Plan p = twoFrames("/farm/out");
    Pipeline pipe;
    pipe.binDir = "/bin dir";
    const std::string merge = "\"$bin/exrdeepmerge\" \"${tiles[@]}\" -o \"$farm/$name.exr\" "
                              "--threads \"$threads\" --force || finish $? \"$status\"";
    std::string s = mergeScript(p, pipe);
    EXPECT_TRUE(hasLine(s, "farm='/farm/out'"));
    EXPECT_TRUE(hasLine(s, "bin='/bin dir'"));
    EXPECT_TRUE(hasLine(s, merge));
    EXPECT_TRUE(hasLine(s, "finish 0 \"$status\""));
    EXPECT_EQ(s.find("exrdeepcollapse"), std::string::npos);
    EXPECT_EQ(s.find("exrdeepflatten"), std::string::npos);
    EXPECT_EQ(s.find("@FINISHING@"), std::string::npos);

    pipe.collapse = "recommended";
    pipe.flatten = "png";
    s = mergeScript(p, pipe);
    EXPECT_TRUE(hasLine(s, "\"$bin/exrdeepcollapse\" \"$farm/$name.exr\" -o "
                           "\"$farm/$name.collapsed.exr\" --preset 'recommended' --threads "
                           "\"$threads\" --force >&2 || finish $? \"$status\""));
    EXPECT_TRUE(hasLine(s, "\"$bin/exrdeepflatten\" \"$farm/$name.collapsed.exr\" -o "
                           "\"$farm/$name.png\" --threads \"$threads\" --force || finish $? "
                           "\"$status\""));
    EXPECT_LT(s.find("exrdeepmerge\" \"${tiles"), s.find("exrdeepcollapse\" \""));
    EXPECT_LT(s.find("exrdeepcollapse\" \""), s.find("exrdeepflatten\" \""));

    pipe.collapse.clear();
    pipe.flatten = "exr";
    EXPECT_TRUE(hasLine(mergeScript(p, pipe),
                        "\"$bin/exrdeepflatten\" \"$farm/$name.exr\" -o \"$farm/$name.exr\" "
                        "--threads \"$threads\" --force || finish $? \"$status\""));
}

TEST(JobScripts, WriteJobFiles) {
    TestFolder dir;
    const Plan p = twoFrames(dir / "job");
    Pipeline pipe;
    pipe.binDir = dir / "bin";
    writeJobFiles(p, pipe);
    for (const char* sub : {"scripts", "tiles", "logs", "status"})
        EXPECT_TRUE(fs::is_directory(dir / "job/" + sub)) << sub;
    EXPECT_EQ(readText(dir / "job/tasks.tsv"), tasksTable(p));
    EXPECT_EQ(readText(dir / "job/scripts/tile.sh"), tileScript(p, pipe));
    EXPECT_EQ(readText(dir / "job/scripts/merge.sh"), mergeScript(p, pipe));
    struct stat st {};
    ASSERT_EQ(::stat((dir / "job/scripts/tile.sh").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0755u);
    ASSERT_EQ(::stat((dir / "job/tasks.tsv").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0111, 0u);

    writeText(dir / "file", "");
    Plan blocked = p;
    blocked.out = dir / "file";
    EXPECT_EQ(errorOf([&] {
                  writeJobFiles(blocked, pipe);
              }).rfind(dir / "file/scripts: cannot create it: ", 0),
              0u);
}

// The scripts themselves, run by bash with stand-ins for deeprender and exrdeepmerge, in a folder
// whose path has a space and a quote.
class RunScripts : public ::testing::Test {
protected:
    void SetUp() override {
        out = dir / "farm dir/it's";
        plan = twoFrames(out);
        pipe.binDir = dir / "bin";
        pipe.renderArgs = {"--samples", "4"};
        // deeprender: records its arguments; a "broken" scene fails as a missing mesh does.
        writeScript(dir / "bin/deeprender",
                    "printf '[%s]' \"$@\" > \"$3.args\"\n"
                    "echo 'reading the scene' >&2\n"
                    "case $1 in *broken*) printf 'deeprender: %s: objects[3].file: mesh file not "
                    "found\\n\\n' \"$1\" >&2; exit 1;; esac\n"
                    "touch \"$3\"\n");
        // exrdeepmerge TILE... -o OUT --threads N --force: records its arguments beside OUT.
        writeScript(dir / "bin/exrdeepmerge", "o=${@: -4:1}\n"
                                              "printf '[%s]' \"$@\" > \"$o.args\"\n"
                                              "touch \"$o\"\n");
        writeJobFiles(plan, pipe);
    }
    Captured run(const std::string& script, const std::vector<std::string>& args) {
        std::vector<std::string> command = {"bash", out + "/scripts/" + script};
        command.insert(command.end(), args.begin(), args.end());
        return capture(command);
    }
    TestFolder dir;
    std::string out;
    Plan plan;
    Pipeline pipe;
};

TEST_F(RunScripts, TileRendersItsCropAndWritesItsStatus) {
    const Captured c = run("tile.sh", {"1", "3"});
    EXPECT_EQ(c.status, 0) << c.err;
    EXPECT_EQ(readText(out + "/tiles/frame.0001.r0c1.exr.args"),
              "[" + out + "/scenes/shot one.json][-o][" + out +
                  "/tiles/frame.0001.r0c1.exr][--crop][5,0,9,5][--threads][3][--quiet][--force]["
                  "--samples][4]");
    EXPECT_TRUE(fs::exists(out + "/tiles/frame.0001.r0c1.exr"));
    EXPECT_EQ(readText(out + "/logs/frame.0001.r0c1.log"), "reading the scene\n");
    const TaskStatus s = readStatus(out + "/status/frame.0001.r0c1.rc");
    EXPECT_TRUE(s.present);
    EXPECT_EQ(s.status, 0);
    EXPECT_LE(s.start, s.end);
    EXPECT_FALSE(s.host.empty());
    EXPECT_EQ(s.restarts, 0);
    const TaskStart started = readStart(out + "/status/frame.0001.r0c1.run");
    EXPECT_TRUE(started.present);
    EXPECT_DOUBLE_EQ(started.start, s.start);
    EXPECT_EQ(started.host, s.host);
}

TEST_F(RunScripts, RequeuedTileStartsCleanAndRecordsItsRestart) {
    // What a task killed with its node leaves: deeprender's temporary file, an old start record.
    testing::writeText(out + "/tiles/.frame.0001.r0c1.tmp4242-0.exr", "half a tile");
    testing::writeText(out + "/status/frame.0001.r0c1.run", "1 lostnode 0 41\n");
    const Captured c = capture({"env", "SLURM_ARRAY_TASK_ID=1", "SLURM_RESTART_COUNT=1",
                                "SLURM_JOB_ID=45", "bash", out + "/scripts/tile.sh", "0"});
    EXPECT_EQ(c.status, 0) << c.err;
    EXPECT_FALSE(fs::exists(out + "/tiles/.frame.0001.r0c1.tmp4242-0.exr"));
    EXPECT_TRUE(fs::exists(out + "/tiles/frame.0001.r0c1.exr"));
    EXPECT_EQ(readStatus(out + "/status/frame.0001.r0c1.rc").restarts, 1);
    const TaskStart started = readStart(out + "/status/frame.0001.r0c1.run");
    EXPECT_EQ(started.restarts, 1);
    EXPECT_NE(started.host, "lostnode");
    EXPECT_NE(readText(out + "/status/frame.0001.r0c1.run").find(" 1 45\n"), std::string::npos);
}

TEST_F(RunScripts, MergeRemovesAKilledMergesTemporaryOutput) {
    for (const char* t : {"0", "1"}) run("tile.sh", {t, "1"});
    testing::writeText(out + "/.frame.0001.tmp99-0.exr", "half a frame");
    testing::writeText(out + "/.frame.00010.tmp99-0.exr", "another frame's");
    const Captured c = run("merge.sh", {"0001", "1"});
    EXPECT_EQ(c.status, 0) << c.err;
    EXPECT_FALSE(fs::exists(out + "/.frame.0001.tmp99-0.exr"));
    EXPECT_TRUE(fs::exists(out + "/.frame.00010.tmp99-0.exr"));
}

TEST_F(RunScripts, SlurmArrayTaskIsOffsetPlusIndex) {
    const Captured c = capture({"env", "SLURM_ARRAY_TASK_ID=1", "SLURM_CPUS_PER_TASK=2", "bash",
                                out + "/scripts/tile.sh", "2"});
    EXPECT_EQ(c.status, 1); // task 3: frame 2's r0c1, the broken scene
    EXPECT_NE(readText(out + "/tiles/frame.0002.r0c1.exr.args").find("[--threads][2]"),
              std::string::npos);
    const Captured noIndex =
        capture({"env", "-u", "SLURM_ARRAY_TASK_ID", "bash", out + "/scripts/tile.sh", "0"});
    EXPECT_EQ(noIndex.status, 1);
    EXPECT_NE(noIndex.err.find("SLURM_ARRAY_TASK_ID: not a Slurm array task"), std::string::npos)
        << noIndex.err;
}

TEST_F(RunScripts, ResumedArrayTaskReadsItsTaskFromTheList) {
    testing::writeText(out + "/resume/round.1.tasks", "3\n0\n");
    // Index 0 after offset 1: line 2 of the list, task 0 (frame 1's r0c0).
    const Captured c =
        capture({"env", "SLURM_ARRAY_TASK_ID=0", "SLURM_CPUS_PER_TASK=2", "bash",
                 out + "/scripts/tile.sh", "--list", out + "/resume/round.1.tasks", "1"});
    EXPECT_EQ(c.status, 0) << c.err;
    EXPECT_NE(
        readText(out + "/tiles/frame.0001.r0c0.exr.args").find("[--crop][0,0,4,5][--threads][2]"),
        std::string::npos);
    EXPECT_EQ(readStatus(out + "/status/frame.0001.r0c0.rc").status, 0);
    const Captured past = capture({"env", "SLURM_ARRAY_TASK_ID=1", "bash", out + "/scripts/tile.sh",
                                   "--list", out + "/resume/round.1.tasks", "1"});
    EXPECT_EQ(past.status, 2);
    EXPECT_EQ(past.err, "deepfarm: no task 2 in " + out + "/resume/round.1.tasks\n");
}

TEST_F(RunScripts, TaskOutsideTheTable) {
    const Captured c = run("tile.sh", {"4", "1"});
    EXPECT_EQ(c.status, 2);
    EXPECT_EQ(c.err, "deepfarm: task 4 is not in " + out + "/tasks.tsv\n");
}

TEST_F(RunScripts, FailedTileFailsItsMergeNamingIt) {
    for (const char* task : {"0", "1", "2", "3"}) run("tile.sh", {task, "1"});
    const TaskStatus s = readStatus(out + "/status/frame.0002.r0c0.rc");
    EXPECT_TRUE(s.present);
    EXPECT_EQ(s.status, 1);
    EXPECT_EQ(lastLine(out + "/logs/frame.0002.r0c0.log"),
              "deeprender: " + out + "/scenes/broken.json: objects[3].file: mesh file not found");

    Captured c = run("merge.sh", {"0002", "1"});
    EXPECT_EQ(c.status, 1);
    const std::string why =
        "deeprender: " + out + "/scenes/broken.json: objects[3].file: mesh file not found";
    EXPECT_EQ(readText(out + "/logs/frame.0002.merge.log"),
              "deepfarm: frame 0002: tile r0c0 (crop 0,0,4,5) failed with status 1: " + why +
                  "\n"
                  "deepfarm: frame 0002: tile r0c1 (crop 5,0,9,5) failed with status 1: " +
                  why + "\n");
    EXPECT_EQ(readStatus(out + "/status/frame.0002.merge.rc").status, 1);
    EXPECT_FALSE(fs::exists(out + "/frame.0002.exr"));

    c = run("merge.sh", {"0001", "2"});
    EXPECT_EQ(c.status, 0) << readText(out + "/logs/frame.0001.merge.log");
    EXPECT_EQ(readText(out + "/frame.0001.exr.args"),
              "[" + out + "/tiles/frame.0001.r0c0.exr][" + out +
                  "/tiles/frame.0001.r0c1.exr][-o][" + out +
                  "/frame.0001.exr][--threads][2][--force]");
    EXPECT_TRUE(fs::exists(out + "/frame.0001.exr"));
    const TaskStatus m = readStatus(out + "/status/frame.0001.merge.rc");
    EXPECT_TRUE(m.present);
    EXPECT_EQ(m.status, 0);
}

TEST_F(RunScripts, TileWithoutStatusFailsTheMerge) {
    run("tile.sh", {"0", "1"});
    EXPECT_EQ(run("merge.sh", {"0001"}).status, 1);
    EXPECT_EQ(readText(out + "/logs/frame.0001.merge.log"),
              "deepfarm: frame 0001: tile r0c1 (crop 5,0,9,5) ended without a status (cancelled, "
              "out of time or lost): " +
                  out + "/logs/frame.0001.r0c1.log\n");
    EXPECT_EQ(run("merge.sh", {"0009"}).status, 2);
    EXPECT_EQ(readText(out + "/logs/frame.0009.merge.log"),
              "deepfarm: frame 0009 is not in " + out + "/tasks.tsv\n");
}

TEST(JobScripts, CheckRenderArgs) {
    EXPECT_NO_THROW(checkRenderArgs({"--mode", "reyes", "--samples", "16", "--cropx"}));
    for (const char* own : {"-o", "--output", "--crop", "--threads", "--force", "--resolution"}) {
        EXPECT_EQ(errorOf([&] {
                      checkRenderArgs({"--samples", "4", own});
                  }),
                  "--render-args: " + std::string(own) + " is set by deepfarm itself");
        const std::string withValue = std::string(own) + "=1";
        EXPECT_EQ(errorOf([&] { checkRenderArgs({withValue}); }),
                  "--render-args: " + withValue + " is set by deepfarm itself");
    }
}

TEST(JobScripts, CheckTools) {
    TestFolder dir;
    Pipeline pipe;
    pipe.binDir = dir / "bin";
    EXPECT_EQ(errorOf([&] { checkTools(pipe); }),
              dir / "bin/deeprender" +
                  ": not found (--bin-dir names the folder of the toolkit's tools)");
    writeScript(dir / "bin/deeprender", "");
    writeText(dir / "bin/exrdeepmerge", ""); // not executable
    EXPECT_EQ(errorOf([&] { checkTools(pipe); }),
              dir / "bin/exrdeepmerge" +
                  ": not found (--bin-dir names the folder of the toolkit's tools)");
    writeScript(dir / "bin/exrdeepmerge", "");
    EXPECT_NO_THROW(checkTools(pipe));
    pipe.flatten = "png";
    EXPECT_EQ(errorOf([&] { checkTools(pipe); }),
              dir / "bin/exrdeepflatten" +
                  ": not found (--bin-dir names the folder of the toolkit's tools)");
    pipe.collapse = "exact";
    EXPECT_EQ(errorOf([&] { checkTools(pipe); }),
              dir / "bin/exrdeepcollapse" +
                  ": not found (--bin-dir names the folder of the toolkit's tools)");
}

} // namespace
} // namespace deepfarm
