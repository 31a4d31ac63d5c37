#include "local_runner.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <sstream>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::TestFolder;
using testing::writeScript;

// A local job of `frames` frames of `tiles` 1-row tiles each, with stand-in scripts that log
// "start ARGS" and "end ARGS" lines to order.txt (after `seconds`), and print a line.
class LocalRunner : public ::testing::Test {
protected:
    Plan planOf(int frames, int tiles, const std::string& seconds = "0") {
        Plan p;
        p.out = dir.path();
        p.mode = "local";
        p.columns = tiles;
        int task = 0;
        for (int n = 1; n <= frames; ++n) {
            Frame f;
            f.number = n;
            f.label = frameLabel(n);
            f.tiles = splitFrame(8, 2, tiles, 1);
            for (Tile& t : f.tiles) t.task = task++;
            p.frames.push_back(f);
        }
        const std::string order = "'" + dir / "order.txt" + "'";
        for (const char* script : {"tile", "merge"})
            writeScript(dir / "scripts/" + script + ".sh",
                        "echo \"start " + std::string(script) + " $*\" >> " + order + "\n" +
                            "sleep " + seconds + "\n" + "echo \"" + script + " $1 output\"\n" +
                            "echo \"end " + script + " $*\" >> " + order + "\n" +
                            "[ \"$1\" != 0 ]\n"); // task 0 fails
        std::filesystem::create_directories(dir / "logs");
        return p;
    }
    std::vector<std::string> lines() const {
        std::istringstream in(readText(dir / "order.txt"));
        std::vector<std::string> out;
        for (std::string l; std::getline(in, l);) out.push_back(l);
        return out;
    }
    TestFolder dir;
};

TEST_F(LocalRunner, OneSlotRunsEachMergeRightAfterItsTiles) {
    const Plan p = planOf(2, 2);
    runLocally(p, 1, 3, true);
    EXPECT_EQ(lines(),
              (std::vector<std::string>{"start tile 0 3", "end tile 0 3", "start tile 1 3",
                                        "end tile 1 3", "start merge 0001 3", "end merge 0001 3",
                                        "start tile 2 3", "end tile 2 3", "start tile 3 3",
                                        "end tile 3 3", "start merge 0002 3", "end merge 0002 3"}));
    // Each process's own output, in its log; a failed tile (task 0) still lets its merge run.
    EXPECT_EQ(readText(dir / "logs/local.tile.0.out"), "tile 0 output\n");
    EXPECT_EQ(readText(dir / "logs/local.tile.3.out"), "tile 3 output\n");
    EXPECT_EQ(readText(dir / "logs/local.merge.0002.out"), "merge 0002 output\n");
}

TEST_F(LocalRunner, AtMostSlotsAtOnce) {
    const Plan p = planOf(2, 3, "0.2");
    runLocally(p, 2, 1, true);
    int running = 0, most = 0, tilesEnded[2] = {0, 0};
    std::size_t merges = 0;
    for (const std::string& l : lines()) {
        running += l.rfind("start", 0) == 0 ? 1 : -1;
        most = std::max(most, running);
        if (l.rfind("end tile ", 0) == 0) ++tilesEnded[std::stoi(l.substr(9)) / 3];
        // A merge starts after all three tiles of its frame have ended.
        if (l.rfind("start merge 0001", 0) == 0) {
            EXPECT_EQ(tilesEnded[0], 3);
        }
        if (l.rfind("start merge 0002", 0) == 0) {
            EXPECT_EQ(tilesEnded[1], 3);
        }
        merges += l.rfind("end merge", 0) == 0;
    }
    EXPECT_EQ(most, 2);
    EXPECT_EQ(running, 0);
    EXPECT_EQ(merges, 2u);
    EXPECT_EQ(lines().size(), 16u);
}

TEST_F(LocalRunner, AScriptThatCannotStart) {
    const Plan p = planOf(1, 1);
    std::filesystem::remove(dir / "scripts/tile.sh");
    EXPECT_EQ(errorOf([&] { runLocally(p, 1, 1, true); }),
              dir / "scripts/tile.sh" + ": cannot run it: No such file or directory");
}

} // namespace
} // namespace deepfarm
