#include "tile_grid.h"

#include <deep/error.h>

#include <gtest/gtest.h>

#include <vector>

namespace deepfarm {
namespace {

std::string errorOf(const std::string& grid) {
    int c = 0, r = 0;
    try {
        parseTileGrid(grid, c, r);
    } catch (const deep::Error& e) {
        return e.what();
    }
    return "no error";
}

TEST(TileGrid, ParsesColumnsByRows) {
    int c = 0, r = 0;
    parseTileGrid("4x2", c, r);
    EXPECT_EQ(c, 4);
    EXPECT_EQ(r, 2);
    parseTileGrid("256x1", c, r);
    EXPECT_EQ(c, 256);
    EXPECT_EQ(r, 1);
}

TEST(TileGrid, RefusesBadGrids) {
    const std::string expected = "--tiles: expected COLUMNSxROWS (1 to 256 each), got \"2\"";
    EXPECT_EQ(errorOf("2"), expected);
    for (const char* bad : {"0x2", "2x0", "257x1", "1x257", "2X2", "2x2x", "2x2 ", "-1x2", "", "x"})
        EXPECT_EQ(errorOf(bad), "--tiles: expected COLUMNSxROWS (1 to 256 each), got \"" +
                                    std::string(bad) + "\"")
            << bad;
}

TEST(TileGrid, EvenSplitOf96x54In2x2) {
    const std::vector<Tile> t = splitFrame(96, 54, 2, 2);
    ASSERT_EQ(t.size(), 4u);
    EXPECT_EQ(t[0].name, "r0c0");
    EXPECT_EQ(t[0].crop(), "0,0,47,26");
    EXPECT_EQ(t[1].name, "r0c1");
    EXPECT_EQ(t[1].crop(), "48,0,95,26");
    EXPECT_EQ(t[2].name, "r1c0");
    EXPECT_EQ(t[2].crop(), "0,27,47,53");
    EXPECT_EQ(t[3].name, "r1c1");
    EXPECT_EQ(t[3].crop(), "48,27,95,53");
    for (const Tile& tile : t) EXPECT_EQ(tile.task, 0);
}

TEST(TileGrid, UnevenSplitOf97x55In3x2) {
    // 97 = 32 + 32 + 33 columns, 55 = 27 + 28 rows.
    const std::vector<Tile> t = splitFrame(97, 55, 3, 2);
    ASSERT_EQ(t.size(), 6u);
    const char* names[] = {"r0c0", "r0c1", "r0c2", "r1c0", "r1c1", "r1c2"};
    const char* crops[] = {"0,0,31,26",  "32,0,63,26",  "64,0,96,26",
                           "0,27,31,54", "32,27,63,54", "64,27,96,54"};
    for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(t[i].name, names[i]);
        EXPECT_EQ(t[i].crop(), crops[i]);
    }
}

TEST(TileGrid, OnePixelColumnsAndOneTile) {
    const std::vector<Tile> columns = splitFrame(3, 2, 3, 1);
    ASSERT_EQ(columns.size(), 3u);
    EXPECT_EQ(columns[0].crop(), "0,0,0,1");
    EXPECT_EQ(columns[1].crop(), "1,0,1,1");
    EXPECT_EQ(columns[2].crop(), "2,0,2,1");
    const std::vector<Tile> whole = splitFrame(640, 360, 1, 1);
    ASSERT_EQ(whole.size(), 1u);
    EXPECT_EQ(whole[0].name, "r0c0");
    EXPECT_EQ(whole[0].crop(), "0,0,639,359");
}

// Every pixel in exactly one tile, for frames divisible by the grid and frames that are not.
TEST(TileGrid, TilesCoverTheFrameExactlyOnce) {
    for (int w : {1, 7, 16, 97, 101})
        for (int h : {1, 5, 54, 55})
            for (int c = 1; c <= std::min(w, 9); ++c)
                for (int r = 1; r <= std::min(h, 7); ++r) {
                    std::vector<int> hits(std::size_t(w) * h, 0);
                    int minW = w, maxW = 0, minH = h, maxH = 0;
                    for (const Tile& t : splitFrame(w, h, c, r)) {
                        ASSERT_LE(t.x0, t.x1);
                        ASSERT_LE(t.y0, t.y1);
                        ASSERT_GE(t.x0, 0);
                        ASSERT_GE(t.y0, 0);
                        ASSERT_LT(t.x1, w);
                        ASSERT_LT(t.y1, h);
                        minW = std::min(minW, t.x1 - t.x0 + 1);
                        maxW = std::max(maxW, t.x1 - t.x0 + 1);
                        minH = std::min(minH, t.y1 - t.y0 + 1);
                        maxH = std::max(maxH, t.y1 - t.y0 + 1);
                        for (int y = t.y0; y <= t.y1; ++y)
                            for (int x = t.x0; x <= t.x1; ++x) ++hits[std::size_t(y) * w + x];
                    }
                    for (int n : hits) ASSERT_EQ(n, 1) << w << "x" << h << " in " << c << "x" << r;
                    EXPECT_LE(maxW - minW, 1) << w << " in " << c;
                    EXPECT_LE(maxH - minH, 1) << h << " in " << r;
                }
}

TEST(TileGrid, RefusesAGridLargerThanTheFrame) {
    try {
        splitFrame(8, 8, 9, 1);
        FAIL() << "no error";
    } catch (const deep::Error& e) {
        EXPECT_STREQ(e.what(), "--tiles: a 9x1 grid does not fit a 8x8 frame");
    }
    EXPECT_THROW(splitFrame(8, 4, 2, 5), deep::Error);
    EXPECT_NO_THROW(splitFrame(8, 4, 8, 4));
}

} // namespace
} // namespace deepfarm
