#include "frame_range.h"

#include "test_support.h"

#include <deep/error.h>

#include <gtest/gtest.h>

namespace deepfarm {
namespace {

using testing::errorOf;
TEST(FrameRange, RangesAndSingleFrames) {
    EXPECT_EQ(parseFrameRange("1-3"), (std::vector<int>{1, 2, 3}));
    EXPECT_EQ(parseFrameRange("7"), (std::vector<int>{7}));
    EXPECT_EQ(parseFrameRange("0-0"), (std::vector<int>{0}));
    EXPECT_EQ(parseFrameRange("0007-9"), (std::vector<int>{7, 8, 9}));
    const std::vector<int> longest = parseFrameRange("5-100004");
    ASSERT_EQ(longest.size(), 100000u);
    EXPECT_EQ(longest.front(), 5);
    EXPECT_EQ(longest.back(), 100004);
}

TEST(FrameRange, RefusesWhatIsNotARange) {
    for (const char* bad :
         {"3-x", "x", "", "1-2-3", "1..3", "+1-3", "1-+3", "1 -3", " 1-3", "1-3 ", "1,2", "-3"})
        EXPECT_EQ(errorOf([&] { parseFrameRange(bad); }),
                  "--frames: expected FIRST-LAST or FRAME, got \"" + std::string(bad) + "\"")
            << bad;
}

TEST(FrameRange, RefusesBackwardAndHugeRanges) {
    EXPECT_EQ(errorOf([] { parseFrameRange("5-3"); }),
              "--frames: 5-3 is not a range of frame numbers");
    EXPECT_EQ(errorOf([] { parseFrameRange("0-100000"); }),
              "--frames: 0-100000 is not a range of frame numbers");
}

TEST(ScenePattern, TellsPatternsFromNames) {
    EXPECT_TRUE(isPattern("shot.%04d.json"));
    EXPECT_TRUE(isPattern("shot.%d.json"));
    EXPECT_TRUE(isPattern("shot.%s.json")); // a pattern, refused when expanded
    EXPECT_TRUE(isPattern("100%%.%d.json"));
    EXPECT_TRUE(isPattern("trailing%"));
    EXPECT_FALSE(isPattern("shot.0001.json"));
    EXPECT_FALSE(isPattern("100%%.json"));
    EXPECT_FALSE(isPattern(""));
}

TEST(ScenePattern, ExpandsTheOneConversion) {
    EXPECT_EQ(expandPattern("shot.%04d.json", 7), "shot.0007.json");
    EXPECT_EQ(expandPattern("shot.%04d.json", 12345), "shot.12345.json");
    EXPECT_EQ(expandPattern("shot.%4d.json", 7), "shot.   7.json");
    EXPECT_EQ(expandPattern("shot.%d.json", 7), "shot.7.json");
    EXPECT_EQ(expandPattern("%d", 0), "0");
    EXPECT_EQ(expandPattern("100%%/f%03d", 42), "100%/f042");
    EXPECT_EQ(expandPattern("a%%b", 1), "a%b");
}

TEST(ScenePattern, RefusesOtherConversions) {
    for (const char* bad :
         {"shot.%s.json", "shot.%d.%d.json", "shot.%04x.json", "shot.%", "shot.%04", "%-4d", "%ld"})
        EXPECT_EQ(errorOf([&] { expandPattern(bad, 1); }),
                  std::string(bad) +
                      ": a scene pattern takes one %d, %4d or %04d (the frame number)")
            << bad;
}

} // namespace
} // namespace deepfarm
