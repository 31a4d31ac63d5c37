// Every class of mask bit pattern, every known flag bit and partial count, volumes, and HALF,
// FLOAT and UINT channels survive a write and a read bit for bit, in every layout and deep
// compression; plus what the writer puts in the file (channels, deepImageState, attributes) and
// reading the older OpenDCX channel names.
#include "compare.h"
#include "test_data.h"

#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/exr_io.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

using namespace deep;

namespace {

Mask words(std::uint32_t low, std::uint32_t high) {
    return Mask(high) << 32 | low;
}

float fromBits(std::uint32_t b) {
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
}

std::vector<Mask> maskPatterns() {
    std::vector<Mask> m = {kMaskEmpty,     kMaskFull,       kMaskLeftHalf,
                           kMaskRightHalf, kMaskBottomHalf, kMaskTopHalf};
    for (int b = 0; b < 64; ++b) m.push_back(Mask(1) << b);
    const std::uint32_t special[] = {
        0x7fc00000, 0x7fc00001, 0xffc12345, 0x7fffffff,             // quiet NaNs with payloads
        0x7fa5c996, 0xffb053a6, 0x7fb30175, 0x7f800001, 0xff800001, // signalling NaNs
        0x7f800000, 0xff800000,                                     // infinities
        0x00000001, 0x007fffff, 0x80000001, 0x807fffff, 0x00400000, // denormals, both signs
        0x80000000, 0xbf800000, 0xf0f0f0f0, 0xff7fffff,             // negative floats, -0
    };
    for (std::uint32_t w : special) {
        m.push_back(words(w, 0));
        m.push_back(words(0, w));
        m.push_back(words(w, w));
        m.push_back(words(w, ~w));
        m.push_back(words(~w, w));
    }
    std::mt19937_64 rng(20240613);
    for (int i = 0; i < 64; ++i) m.push_back(rng());
    return m;
}

std::vector<Flags> flagPatterns() {
    std::vector<Flags> f = {0,
                            kFlagHardSurface,
                            kFlagMatte,
                            kFlagAdditive,
                            3,
                            5,
                            6,
                            7,
                            0x08 /* unknown, carried */,
                            0xFF00,
                            0xFF07,
                            0xFFFF};
    for (int n : {1, 2, 17, 128, 254, 255}) {
        f.push_back(withPartialCount(kFlagAdditive, n));
        f.push_back(withPartialCount(kFlagAdditive | kFlagHardSurface, n));
    }
    return f;
}

// Half bit patterns, including NaN payloads, infinities, denormals and -0.
std::vector<std::uint16_t> halfPatterns() {
    std::vector<std::uint16_t> h = {0x0000, 0x8000, 0x3c00, 0xbc00, 0x7bff, 0xfbff, 0x0001, 0x03ff,
                                    0x8001, 0x7c00, 0xfc00, 0x7e00, 0x7e01, 0xfe55, 0x7c01, 0x7d23};
    std::mt19937 rng(5);
    for (int i = 0; i < 48; ++i) h.push_back(std::uint16_t(rng()));
    return h;
}

// A 37x23 image at an odd origin with 0..4 samples a pixel, every pattern above used.
DeepImage patternImage(ChannelType depthType = ChannelType::Float) {
    const Box2i dw(Imath::V2i(-3, 5), Imath::V2i(33, 27));
    DeepImage image(dw, Box2i(Imath::V2i(0, 0), Imath::V2i(39, 29)),
                    {{"R", ChannelType::Half},
                     {"A", ChannelType::Half},
                     {"extra.v", ChannelType::Float},
                     {"id", ChannelType::Uint}});
    std::mt19937 rng(99);
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (auto& c : counts) c = rng() % 5;
    image.setSampleCounts(counts);
    image.setHasMasks(true);
    image.setHasZBack(true);
    image.setDepthType(depthType);
    const auto masks = maskPatterns();
    const auto flags = flagPatterns();
    const auto halves = halfPatterns();
    const int R = image.findChannel("R"), A = image.findChannel("A"),
              V = image.findChannel("extra.v"), I = image.findChannel("id");
    EXPECT_GT(image.sampleCount(), masks.size());
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        image.masks()[i] = masks[i % masks.size()];
        image.flags()[i] = flags[i % flags.size()];
        float zf = float(rng() % 1000) / 8.0f;
        if (depthType == ChannelType::Half) zf = float(Imath::half(zf));
        image.zFront()[i] = zf;
        const int kind = int(rng() % 4);
        image.zBack()[i] = kind == 0   ? zf
                           : kind == 3 ? std::numeric_limits<float>::infinity()
                                       : zf + float(rng() % 64) / 4.0f;
        Imath::half h;
        h.setBits(halves[i % halves.size()]);
        image.channelData(R)[i] = float(h);
        h.setBits(halves[(i * 7 + 3) % halves.size()]);
        image.channelData(A)[i] = float(h);
        // FLOAT channels take any bits, the mask patterns' words included.
        image.channelData(V)[i] =
            fromBits(std::uint32_t(masks[(i * 3) % masks.size()] >> (i % 2 ? 32 : 0)));
        image.uintData(I)[i] = i % 11 == 0 ? 0xFFFFFFFFu : std::uint32_t(rng());
    }
    return image;
}

std::vector<std::string> fileChannels(const std::string& path) {
    Imf::MultiPartInputFile file(path.c_str());
    std::vector<std::string> names;
    for (auto it = file.header(0).channels().begin(); it != file.header(0).channels().end(); ++it)
        names.push_back(it.name());
    return names;
}

Imf::PixelType fileChannelType(const std::string& path, const char* name) {
    Imf::MultiPartInputFile file(path.c_str());
    const Imf::Channel* c = file.header(0).channels().findChannel(name);
    return c ? c->type : Imf::NUM_PIXELTYPES;
}

int fileState(const std::string& path) {
    Imf::MultiPartInputFile file(path.c_str());
    const auto* a =
        file.header(0).findTypedAttribute<Imf::DeepImageStateAttribute>("deepImageState");
    return a ? int(a->value()) : -1;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
}

} // namespace

TEST(MaskPatterns, EveryPatternSurvivesEveryLayoutAndCompression) {
    const std::string dir = deeptest::scratchDir("mask_patterns");
    for (ChannelType depth : {ChannelType::Float, ChannelType::Half}) {
        const DeepImage image = patternImage(depth);
        const DeepState measured = measureState(image).state;
        for (bool tiled : {false, true})
            for (bool decreasing : {false, true})
                for (Compression comp : {Compression::None, Compression::Rle, Compression::Zips}) {
                    if (tiled && decreasing) continue;
                    DeepImage src = image;
                    if (decreasing) src.header().lineOrder() = Imf::DECREASING_Y;
                    WriteOptions wo;
                    wo.tiled = tiled;
                    wo.compression = comp;
                    wo.tileWidth = 16;
                    wo.tileHeight = 8;
                    const std::string path = dir + "/patterns.exr";
                    writeDeepImage(path, src, wo);
                    const std::string what = std::string(tiled ? "tiled " : "scanline ") +
                                             (decreasing ? "decreasing " : "") + toString(comp) +
                                             " depth " + toString(depth);
                    const DeepImage back = readDeepImage(path);
                    EXPECT_EQ(deeptest::bitDifference(image, back), "") << what;
                    EXPECT_TRUE(back.hasMasks()) << what;
                    EXPECT_EQ(back.depthType(), depth) << what;
                    EXPECT_EQ(back.state(), measured) << what;
                    EXPECT_EQ(fileState(path), int(measured)) << what;
                    EXPECT_EQ(fileChannelType(path, "deepabuf.sp1"), Imf::FLOAT) << what;
                    EXPECT_EQ(fileChannelType(path, "deepabuf.sp2"), Imf::FLOAT) << what;
                    EXPECT_EQ(fileChannelType(path, "deepmeta.flags"), Imf::FLOAT) << what;
                    EXPECT_EQ(fileChannelType(path, "id"), Imf::UINT) << what;
                    EXPECT_EQ(fileChannelType(path, "R"), Imf::HALF) << what;
                    EXPECT_EQ(fileChannelType(path, "Z"), Imf::PixelType(int(depth))) << what;
                }
    }
}

TEST(MaskPatterns, PatternsAreWhatTheyClaim) {
    // Guards the generator: the special words really are NaNs, denormals and negatives as floats.
    std::size_t sNaN = 0, qNaN = 0, denormal = 0, negative = 0;
    for (Mask m : maskPatterns())
        for (std::uint32_t w : {std::uint32_t(m), std::uint32_t(m >> 32)}) {
            const float f = fromBits(w);
            if (std::isnan(f))
                ++((w & 0x00400000) ? qNaN : sNaN);
            else if (std::fpclassify(f) == FP_SUBNORMAL)
                ++denormal;
            else if (std::signbit(f))
                ++negative;
        }
    EXPECT_GE(sNaN, 20u);
    EXPECT_GE(qNaN, 20u);
    EXPECT_GE(denormal, 20u);
    EXPECT_GE(negative, 20u);
}

TEST(MaskPatterns, LegacyImageWritesNoMaskChannels) {
    const std::string dir = deeptest::scratchDir("mask_patterns_legacy");
    DeepImage image = patternImage();
    std::fill(image.masks(), image.masks() + image.sampleCount(), kMaskEmpty);
    std::fill(image.flags(), image.flags() + image.sampleCount(), kFlagsNone);
    image.setHasMasks(false);
    const std::string path = dir + "/legacy.exr";
    writeDeepImage(path, image);
    const auto names = fileChannels(path);
    EXPECT_EQ(names, (std::vector<std::string>{"A", "R", "Z", "ZBack", "extra.v", "id"}));
    const DeepImage back = readDeepImage(path);
    EXPECT_FALSE(back.hasMasks());
    EXPECT_EQ(deeptest::bitDifference(image, back), "");

    // A legacy-marked image whose samples do hold masks: written without them, with a warning.
    {
        DeepImage marked = patternImage();
        marked.setHasMasks(false);
        std::vector<std::string> warnings;
        setLogHandler([&](const std::string& m) { warnings.push_back(m); });
        writeDeepImage(dir + "/marked.exr", marked);
        setLogHandler(
            [](const std::string& m) { std::fprintf(stderr, "warning: %s\n", m.c_str()); });
        ASSERT_EQ(warnings.size(), 1u);
        EXPECT_NE(warnings[0].find("marked.exr"), std::string::npos) << warnings[0];
        EXPECT_NE(warnings[0].find("written without them"), std::string::npos) << warnings[0];
        EXPECT_FALSE(readDeepImage(dir + "/marked.exr").hasMasks());
        warnings.clear();
        setLogHandler([&](const std::string& m) { warnings.push_back(m); });
        writeDeepImage(path, image); // all masks empty: nothing to say
        setLogHandler(
            [](const std::string& m) { std::fprintf(stderr, "warning: %s\n", m.c_str()); });
        EXPECT_TRUE(warnings.empty());
    }

    // Asked for, the channels are written even for a legacy image.
    WriteOptions wo;
    wo.writeMasks = true;
    writeDeepImage(path, image, wo);
    EXPECT_TRUE(contains(fileChannels(path), "deepabuf.sp1"));
    EXPECT_TRUE(contains(fileChannels(path), "deepmeta.flags"));
    EXPECT_TRUE(readDeepImage(path).hasMasks());
}

namespace {

// Writes a 5x3 deep scanline file with OpenEXR's own API, masks and HALF flags under the older
// OpenDCX names (spmask.1, spmask.2 and `flagsName`), one or two samples a pixel.
void writeOldNames(const std::string& path, const char* flagsName, const std::vector<Mask>& masks,
                   const std::vector<float>& flags) {
    const int w = 5, h = 3;
    const Box2i dw(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1));
    Imf::Header header(dw, dw);
    header.setType(Imf::DEEPSCANLINE);
    header.compression() = Imf::ZIPS_COMPRESSION;
    header.channels().insert("A", Imf::Channel(Imf::HALF));
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    header.channels().insert("spmask.1", Imf::Channel(Imf::FLOAT));
    header.channels().insert("spmask.2", Imf::Channel(Imf::FLOAT));
    header.channels().insert(flagsName, Imf::Channel(Imf::HALF));
    std::vector<unsigned> counts(w * h);
    std::size_t total = 0;
    for (int p = 0; p < w * h; ++p) total += counts[std::size_t(p)] = 1 + p % 2;
    ASSERT_EQ(total, masks.size());
    std::vector<Imath::half> alpha(total), flagHalves(total);
    std::vector<float> z(total), low(total), high(total);
    for (std::size_t i = 0; i < total; ++i) {
        alpha[i] = Imath::half(0.25f * float(i % 5));
        flagHalves[i] = Imath::half(flags[i]);
        z[i] = 1.0f + float(i);
        low[i] = fromBits(std::uint32_t(masks[i]));
        high[i] = fromBits(std::uint32_t(masks[i] >> 32));
    }
    std::vector<char*> pa, pz, pl, ph, pf;
    for (std::size_t p = 0, at = 0; p < counts.size(); at += counts[p++]) {
        pa.push_back(reinterpret_cast<char*>(&alpha[at]));
        pz.push_back(reinterpret_cast<char*>(&z[at]));
        pl.push_back(reinterpret_cast<char*>(&low[at]));
        ph.push_back(reinterpret_cast<char*>(&high[at]));
        pf.push_back(reinterpret_cast<char*>(&flagHalves[at]));
    }
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()),
                                         sizeof(unsigned), sizeof(unsigned) * w));
    auto slice = [&](const char* name, Imf::PixelType t, std::vector<char*>& ptrs,
                     std::size_t size) {
        fb.insert(name, Imf::DeepSlice(t, reinterpret_cast<char*>(ptrs.data()), sizeof(char*),
                                       sizeof(char*) * w, size));
    };
    slice("A", Imf::HALF, pa, 2);
    slice("Z", Imf::FLOAT, pz, 4);
    slice("spmask.1", Imf::FLOAT, pl, 4);
    slice("spmask.2", Imf::FLOAT, ph, 4);
    slice(flagsName, Imf::HALF, pf, 2);
    Imf::DeepScanLineOutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

} // namespace

TEST(MaskPatterns, OlderOpenDcxNamesReadAsMasksAndFlags) {
    const std::string dir = deeptest::scratchDir("mask_patterns_old");
    // 5x3 pixels with 1 + p % 2 samples: 22 samples.
    std::vector<Mask> masks = {kMaskFull,
                               kMaskEmpty,
                               kMaskLeftHalf,
                               words(0x7fc00001, 0x7fa5c996),
                               words(0x00000001, 0x80000001),
                               Mask(1) << 63};
    std::mt19937_64 rng(3);
    while (masks.size() < 22) masks.push_back(rng());
    // HALF holds these integers exactly (0xFF00 = 65280 is a multiple of 32).
    const float flagValues[] = {0, 1, 2, 3, 4, 7, 256, 3840, 65280, 1 + 256 * 3, 5 + 512};
    std::vector<float> flags;
    for (std::size_t i = 0; i < masks.size(); ++i) flags.push_back(flagValues[i % 11]);
    for (const char* flagsName : {"spmask.3", "spmask.flags"}) {
        const std::string path = dir + "/old.exr";
        writeOldNames(path, flagsName, masks, flags);
        const DeepImage image = readDeepImage(path);
        EXPECT_TRUE(image.hasMasks()) << flagsName;
        ASSERT_EQ(image.sampleCount(), masks.size());
        // Only A is an ordinary channel: the spmask channels became masks and flags.
        ASSERT_EQ(image.channelCount(), 1) << flagsName;
        EXPECT_EQ(image.channels()[0].name, "A");
        for (std::size_t i = 0; i < masks.size(); ++i) {
            EXPECT_EQ(image.masks()[i], masks[i]) << flagsName << " sample " << i;
            EXPECT_EQ(image.flags()[i], Flags(flags[i])) << flagsName << " sample " << i;
        }
        // Written again, they take the 2.x names and keep every bit.
        const std::string again = dir + "/new.exr";
        writeDeepImage(again, image);
        const auto names = fileChannels(again);
        EXPECT_TRUE(contains(names, "deepabuf.sp1"));
        EXPECT_TRUE(contains(names, "deepmeta.flags"));
        EXPECT_FALSE(contains(names, "spmask.1"));
        EXPECT_FALSE(contains(names, flagsName));
        EXPECT_EQ(deeptest::bitDifference(image, readDeepImage(again)), "");
    }
}

TEST(MaskPatterns, HeaderAttributesSurviveARoundTrip) {
    const std::string dir = deeptest::scratchDir("mask_patterns_attrs");
    DeepImage image = readDeepImage(deeptest::sharedData("opendcx/dcx_random.exr"));
    image.header().insert("owner", Imf::StringAttribute("libdeep mask test"));
    image.header().insert("exposure", Imf::FloatAttribute(-1.25f));
    const std::string path = dir + "/attrs.exr";
    writeDeepImage(path, image);
    const DeepImage back = readDeepImage(path);
    const auto* s = back.header().findTypedAttribute<Imf::StringAttribute>("owner");
    const auto* f = back.header().findTypedAttribute<Imf::FloatAttribute>("exposure");
    ASSERT_TRUE(s);
    ASSERT_TRUE(f);
    EXPECT_EQ(s->value(), "libdeep mask test");
    EXPECT_EQ(f->value(), -1.25f);
    // OpenDCX wrote decreasing y; the rewrite keeps the line order and every sample.
    EXPECT_EQ(back.header().lineOrder(), Imf::DECREASING_Y);
    EXPECT_EQ(deeptest::bitDifference(image, back), "");
}

TEST(MaskPatterns, WrittenDeepImageStateIsTheMeasuredOne) {
    const std::string dir = deeptest::scratchDir("mask_patterns_state");
    const std::string path = dir + "/state.exr";
    const Box2i dw(Imath::V2i(0, 0), Imath::V2i(1, 0));
    struct Case {
        float z[2], zb[2];
        DeepState expected;
    };
    const Case cases[] = {
        {{1, 2}, {1, 2}, DeepState::Tidy},           // sorted, disjoint
        {{2, 1}, {2, 1}, DeepState::NonOverlapping}, // disjoint, unsorted
        {{1, 2}, {3, 4}, DeepState::Sorted},         // sorted, overlapping volumes
        {{2, 1}, {4, 3}, DeepState::Messy},          // neither
    };
    for (const Case& c : cases) {
        DeepImage image(dw, {{"A", ChannelType::Half}});
        image.setSampleCounts({2, 0});
        for (int i = 0; i < 2; ++i) {
            image.zFront()[i] = c.z[i];
            image.zBack()[i] = c.zb[i];
        }
        image.setState(DeepState::Tidy); // the claim is replaced by the measurement
        writeDeepImage(path, image);
        EXPECT_EQ(fileState(path), int(c.expected));
        EXPECT_EQ(readDeepImage(path).state(), c.expected);
    }
}
