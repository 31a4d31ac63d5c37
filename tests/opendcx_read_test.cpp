// The files OpenDCX 2.02.02 wrote read back with every sample it wrote (its *.samples.json lists),
// at the listed EXR pixel, with the same mask bits, flags, depths and colours, and nothing else.
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/image_stats.h>

#include <Imath/half.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

using namespace deep;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> sampleLists() {
    std::vector<std::string> files;
    const fs::path dir = deeptest::sharedData("opendcx");
    if (fs::is_directory(dir))
        for (const auto& e : fs::directory_iterator(dir)) {
            const std::string name = e.path().filename().string();
            if (name.size() > 13 && name.compare(name.size() - 13, 13, ".samples.json") == 0)
                files.push_back(e.path().string());
        }
    std::sort(files.begin(), files.end());
    return files;
}

nlohmann::json load(const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
}

std::uint32_t bitsOf(float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

class OpenDcxRead : public ::testing::TestWithParam<std::string> {};

TEST_P(OpenDcxRead, EveryListedSampleIsReadExactly) {
    const nlohmann::json list = load(GetParam());
    const std::string exr =
        (fs::path(GetParam()).parent_path() / list["file"].get<std::string>()).string();
    const DeepImage image = readDeepImage(exr);
    ASSERT_EQ(image.width(), list["width"].get<int>());
    ASSERT_EQ(image.height(), list["height"].get<int>());
    EXPECT_TRUE(image.hasMasks());
    for (const char* name : {"R", "G", "B", "A"}) ASSERT_GE(image.findChannel(name), 0) << name;
    const int R = image.findChannel("R"), G = image.findChannel("G"), B = image.findChannel("B"),
              A = image.findChannel("A");

    std::size_t listed = 0;
    for (const auto& pixel : list["pixels"]) {
        const int x = pixel["x"], y = pixel["y"];
        ASSERT_TRUE(image.contains(x, y));
        const SampleRange r = image.samples(x, y);
        ASSERT_EQ(r.count, pixel["samples"].size()) << "pixel " << x << "," << y;
        for (std::size_t k = 0; k < r.count; ++k, ++listed) {
            const auto& s = pixel["samples"][k];
            const std::size_t i = r.begin + k;
            const std::string where = "pixel " + std::to_string(x) + "," + std::to_string(y) +
                                      " sample " + std::to_string(k);
            ASSERT_EQ(s["x"].get<int>(), x);
            ASSERT_EQ(s["y"].get<int>(), y);
            // The JSON prints each stored float with %.17g: exact, so compare exactly.
            EXPECT_EQ(bitsOf(image.zFront()[i]), bitsOf(s["Zf"].get<float>())) << where;
            EXPECT_EQ(bitsOf(image.zBack()[i]), bitsOf(s["Zb"].get<float>())) << where;
            const Mask mask = std::stoull(s["mask"].get<std::string>(), nullptr, 16);
            EXPECT_EQ(image.masks()[i], mask) << where << std::hex << " 0x" << image.masks()[i];
            EXPECT_EQ(image.flags()[i], s["flags"].get<Flags>()) << where;
            const std::pair<int, const char*> color[] = {{R, "R"}, {G, "G"}, {B, "B"}, {A, "A"}};
            for (const auto& [c, name] : color) {
                const float v = image.channelData(c)[i];
                EXPECT_EQ(v, s[name].get<float>()) << where << " " << name;
                EXPECT_EQ(float(Imath::half(v)), v)
                    << where << " " << name << " is not a half value";
            }
        }
    }
    // Pixels that are not listed are empty.
    EXPECT_EQ(image.sampleCount(), listed);
}

INSTANTIATE_TEST_SUITE_P(SharedData, OpenDcxRead, ::testing::ValuesIn(sampleLists()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string n = fs::path(info.param).filename().string();
                             n = n.substr(0, n.find('.'));
                             for (auto& ch : n)
                                 if (!isalnum(static_cast<unsigned char>(ch))) ch = '_';
                             return n;
                         });

TEST(OpenDcxRead, ThereAreSampleLists) {
    EXPECT_EQ(sampleLists().size(), 6u);
}

// NOTES.md: three mask halves of dcx_random are signalling NaNs, all in sp2 (the high word).
TEST(OpenDcxRead, SignallingNanMaskWordsAreBitExact) {
    const DeepImage image = readDeepImage(deeptest::sharedData("opendcx/dcx_random.exr"));
    struct Expect {
        int x, y, sample;
        std::uint32_t high;
    };
    for (const Expect& e : {Expect{24, 5, 2, 0x7fa5c996u}, Expect{30, 12, 2, 0xffb053a6u},
                            Expect{0, 29, 1, 0x7fb30175u}}) {
        const SampleRange r = image.samples(e.x, e.y);
        ASSERT_GT(r.count, std::uint32_t(e.sample));
        const Mask m = image.masks()[r.begin + std::size_t(e.sample)];
        EXPECT_EQ(std::uint32_t(m >> 32), e.high) << e.x << "," << e.y;
        // Signalling: exponent all ones, quiet bit (bit 22) clear, payload non-zero.
        EXPECT_EQ((e.high >> 23) & 0xFF, 0xFFu);
        EXPECT_EQ(e.high & (1u << 22), 0u);
    }
}

// The census NOTES.md gives of dcx_random, from libdeep's reading of the file.
TEST(OpenDcxRead, RandomFileMatchesTheNotes) {
    const DeepImage image = readDeepImage(deeptest::sharedData("opendcx/dcx_random.exr"));
    const ImageStats s = computeStats(image);
    EXPECT_EQ(s.samples, 3060u);
    EXPECT_EQ(s.pixels - s.pixelsWithSamples, 142u);
    EXPECT_EQ(s.maxSamplesPerPixel, 6u);
    EXPECT_EQ(s.legacyMasks(), 467u);
    EXPECT_EQ(s.fullMasks(), 774u);
    EXPECT_EQ(s.maskCoverage[1], 179u);    // single-bit masks
    EXPECT_EQ(s.hardSurface, 745u + 771u); // flags 1 and 3
    EXPECT_EQ(s.matte, 821u + 771u);       // flags 2 and 3
    EXPECT_EQ(s.volumetric, 723u + 821u);
    EXPECT_EQ(s.pointSamples, 1270u);
    EXPECT_EQ(s.volumeSamples, 1790u);
    std::size_t nanHalves = 0, denormalHalves = 0;
    for (std::size_t i = 0; i < image.sampleCount(); ++i)
        for (std::uint32_t w :
             {std::uint32_t(image.masks()[i]), std::uint32_t(image.masks()[i] >> 32)}) {
            const std::uint32_t exponent = (w >> 23) & 0xFF, mantissa = w & 0x7FFFFF;
            nanHalves += exponent == 0xFF && mantissa != 0;
            denormalHalves += exponent == 0 && mantissa != 0;
        }
    EXPECT_EQ(nanHalves, 1944u);
    EXPECT_EQ(denormalHalves, 140u);
}

} // namespace
