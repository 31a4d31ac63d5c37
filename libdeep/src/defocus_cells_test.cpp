// The memo of footprint covers and cell counts (defocus_cells.h) gives what computing them afresh
// gives, on every lattice, for the disk and a polygon, and holds nothing beyond its bounds.
#include "defocus_cells.h"

#include <gtest/gtest.h>

using namespace deep;
using namespace deep::detail;

namespace {

void expectMemoMatches(const Aperture& aperture) {
    const ApertureShape shape(aperture);
    const int reach = 3;
    CellMemo memo(shape, {4, 7, 13, 25}, reach);
    int partial = 0, full = 0, empty = 0;
    for (int L : {1, 2, 4, 8}) {
        const int maxScale = L == 1 ? 4 : L == 2 ? 7 : L == 4 ? 13 : 25;
        for (int s = -maxScale; s <= maxScale; ++s)
            for (int dy = -reach; dy <= reach; ++dy)
                for (int dx = -reach; dx <= reach; ++dx) {
                    ASSERT_TRUE(memo.held(L, s, dx, dy));
                    const Footprint fp(shape, s);
                    const Footprint::Cover want = fp.classify(L * dx - (L - 1), L * dx + (L - 1),
                                                              L * dy - (L - 1), L * dy + (L - 1));
                    // Asked twice: the second answer comes from the memo.
                    for (int twice = 0; twice < 2; ++twice) {
                        EXPECT_EQ(memo.cover(L, s, dx, dy), want) << L << " " << s;
                        std::array<std::uint8_t, 64> counts{};
                        cellCounts(fp, L, dx, dy, kMaskFull, counts);
                        EXPECT_EQ(memo.counts(L, s, dx, dy), counts) << L << " " << s;
                    }
                    partial += want == Footprint::Partial;
                    full += want == Footprint::Full;
                    empty += want == Footprint::Empty;
                }
    }
    // The cases cover all three answers.
    EXPECT_GT(partial, 100);
    EXPECT_GT(full, 100);
    EXPECT_GT(empty, 100);
}

} // namespace

TEST(DefocusCells, MemoGivesTheFreshCoversAndCountsOfTheDisk) {
    expectMemoMatches(Aperture{});
}

TEST(DefocusCells, MemoGivesTheFreshCoversAndCountsOfAPolygon) {
    expectMemoMatches(Aperture{6, 15.0});
}

TEST(DefocusCells, MemoHoldsOnlyWholeScalesWithinItsBounds) {
    const ApertureShape shape(Aperture{});
    const CellMemo memo(shape, {2, 4, 8, 16}, 2);
    EXPECT_TRUE(memo.held(8, -16, 2, -2));
    EXPECT_FALSE(memo.held(8, 17, 0, 0));
    EXPECT_FALSE(memo.held(4, 9, 0, 0));
    EXPECT_FALSE(memo.held(8, 2.5, 0, 0));
    EXPECT_FALSE(memo.held(8, 3, 3, 0));
    EXPECT_FALSE(memo.held(8, 3, 0, -3));
    EXPECT_FALSE(memo.held(3, 1, 0, 0));
    EXPECT_FALSE(CellMemo().held(8, 0, 0, 0));
}

TEST(DefocusCells, CoversGiveTheCellCountsOfEveryMask) {
    // Masks: full, one subpixel, a row, a column, a checkerboard and pseudo-random ones.
    std::vector<Mask> masks = {kMaskFull,
                               Mask(1),
                               Mask(1) << 63,
                               0xffull << 24,
                               0x0101010101010101ull,
                               0xaa55aa55aa55aa55ull};
    std::uint64_t x = 0x9e3779b97f4a7c15ull;
    for (int i = 0; i < 20; ++i) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        masks.push_back(x);
    }
    for (const Aperture& aperture : {Aperture{}, Aperture{5, 10.0}}) {
        const ApertureShape shape(aperture);
        CellMemo memo(shape, {4, 7, 13, 25}, 3);
        int nonZero = 0;
        for (int L : {1, 2, 4, 8})
            for (int s : {-25, -13, -7, -3, -1, 0, 1, 2, 5, 9, 13, 25}) {
                if (!memo.held(L, s, 0, 0)) continue;
                const Footprint fp(shape, s);
                for (int dy = -3; dy <= 3; ++dy)
                    for (int dx = -3; dx <= 3; ++dx) {
                        const Mask* covers = memo.covers(L, s, dx, dy);
                        ASSERT_NE(covers, nullptr);
                        for (Mask m : masks) {
                            std::array<std::uint8_t, 64> want{};
                            cellCounts(fp, L, dx, dy, m, want);
                            for (int k = 0; k < L * L; ++k) {
                                ASSERT_EQ(bitCount(m & covers[k]), want[std::size_t(k)])
                                    << L << " " << s << " " << dx << " " << dy << " " << k;
                                nonZero += want[std::size_t(k)] > 0;
                            }
                        }
                    }
            }
        EXPECT_GT(nonZero, 10000);
    }
}
