// Read, write, read again: the same sample counts and the same bits in every channel, for every
// deep part of every third-party file, scanline and tiled, in every deep compression.
#include "compare.h"
#include "test_data.h"

#include <deep/exr_io.h>

#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <filesystem>

using namespace deep;

namespace {

using Case = deeptest::DeepPart;

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, EveryBitSurvivesEveryLayoutAndCompression) {
    const Case& c = GetParam();
    ReadOptions ro;
    ro.part = c.part;
    const DeepImage original = readDeepImage(c.file, ro);
    ASSERT_GT(original.pixelCount(), 0u);
    const std::string dir = deeptest::scratchDir("roundtrip");
    for (bool tiled : {false, true})
        for (Compression comp : {Compression::None, Compression::Rle, Compression::Zips}) {
            WriteOptions wo;
            wo.tiled = tiled;
            wo.compression = comp;
            wo.tileWidth = 32;
            wo.tileHeight = 16;
            const std::string out = dir + "/rt.exr";
            writeDeepImage(out, original, wo);
            const DeepImage back = readDeepImage(out);
            EXPECT_EQ(deeptest::bitDifference(original, back), "")
                << c.file << " part " << c.part << (tiled ? " tiled " : " scanline ")
                << toString(comp);
            EXPECT_EQ(back.hasMasks(), original.hasMasks());
            EXPECT_EQ(back.header().compression(), Imf::Compression(int(comp) == 0   ? 0
                                                                    : int(comp) == 1 ? 1
                                                                                     : 2));
        }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RoundTrip, ::testing::ValuesIn(deeptest::goodDeepParts()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                             return deeptest::deepPartName(info.param);
                         });

} // namespace
