// deep::readFlatImage / writeFlatImage: round trips, half rounding with Z kept float, windows,
// channel order, compression, UINT scaling, and refusals as one-line errors naming the file.
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flat_io.h>

#include "test_data.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sys/stat.h>

using namespace deep;

namespace {

Box2i box(int x0, int y0, int x1, int y1) {
    return Box2i(Imath::V2i(x0, y0), Imath::V2i(x1, y1));
}

std::uint32_t bits(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

// A data window off the origin, partly outside the display window; values of every magnitude,
// negative zero, a denormal, infinities and a NaN among them; Z with more precision than half.
FlatImage sampleImage(const std::vector<std::string>& names) {
    FlatImage f(box(-3, 5, 12, 14), box(0, 0, 19, 11), names);
    const float specials[] = {-0.0f,
                              1e-40f,
                              std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity(),
                              std::numeric_limits<float>::quiet_NaN(),
                              65504.0f,
                              1e20f};
    for (int c = 0; c < f.channelCount(); ++c)
        for (std::size_t p = 0; p < f.pixelCount(); ++p) {
            float& v = f.plane(c)[p];
            if (names[std::size_t(c)] == "Z")
                v = 1.0f + 0.0001234567f * float(p);
            else if (p % 17 == 3)
                v = specials[(p / 17 + std::size_t(c)) % 7];
            else
                v = std::sin(0.37f * float(p) + float(c)) * std::pow(10.0f, float(c % 5) - 2.0f);
        }
    return f;
}

// A function that must throw Error with a one-line message starting "path: " and holding `part`.
template <typename F>
void expectError(F&& f, const std::string& path, const std::string& part) {
    try {
        f();
        ADD_FAILURE() << "no error; expected '" << path << ": ..." << part << "'";
    } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;
        EXPECT_NE(m.find(part), std::string::npos) << m;
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
}

// The pixel type of each channel and the compression, as OpenEXR reads the header.
Imf::Header headerOf(const std::string& path) {
    return Imf::InputFile(path.c_str()).header();
}

Imf::PixelType typeOf(const Imf::Header& h, const std::string& channel) {
    const Imf::Channel* c = h.channels().findChannel(channel);
    EXPECT_TRUE(c) << channel;
    return c ? c->type : Imf::NUM_PIXELTYPES;
}

std::size_t differingValues(const FlatImage& a, int ca, const FlatImage& b, int cb) {
    std::size_t n = 0;
    for (std::size_t p = 0; p < a.pixelCount(); ++p)
        n += bits(a.plane(ca)[p]) != bits(b.plane(cb)[p]);
    return n;
}

// Writes a one-channel flat EXR with OpenEXR directly.
void writeChannel(const std::string& path, const Imf::Channel& channel, const void* data,
                  std::size_t xStride, std::size_t yStride, int size) {
    Imf::Header h(size, size);
    h.channels().insert("V", channel);
    Imf::FrameBuffer fb;
    fb.insert("V", Imf::Slice(channel.type, static_cast<char*>(const_cast<void*>(data)), xStride,
                              yStride, channel.xSampling, channel.ySampling));
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(size);
}

} // namespace

TEST(FlatExr, FloatRoundTripIsBitExact) {
    const std::string dir = deeptest::scratchDir("FlatExrFloat");
    const FlatImage f = sampleImage({"R", "G", "B", "A", "Z", "extra.X"});
    writeFlatImage(dir + "/float.exr", f);
    const Imf::Header h = headerOf(dir + "/float.exr");
    EXPECT_EQ(h.compression(), Imf::ZIP_COMPRESSION);
    for (const std::string& name : f.channelNames()) EXPECT_EQ(typeOf(h, name), Imf::FLOAT) << name;
    const FlatImage back = readFlatImage(dir + "/float.exr");
    EXPECT_EQ(back.dataWindow(), box(-3, 5, 12, 14));
    EXPECT_EQ(back.displayWindow(), box(0, 0, 19, 11));
    ASSERT_EQ(back.channelNames(), f.channelNames());
    for (int c = 0; c < f.channelCount(); ++c)
        EXPECT_EQ(differingValues(back, c, f, c), 0u) << f.channelNames()[std::size_t(c)];
}

TEST(FlatExr, HalfRoundsToNearestAndKeepsZFloat) {
    const std::string dir = deeptest::scratchDir("FlatExrHalf");
    const FlatImage f = sampleImage({"R", "A", "Z", "depth.Z"});
    FlatWriteOptions o;
    o.half = true;
    writeFlatImage(dir + "/half.exr", f, o);
    const Imf::Header h = headerOf(dir + "/half.exr");
    EXPECT_EQ(typeOf(h, "R"), Imf::HALF);
    EXPECT_EQ(typeOf(h, "A"), Imf::HALF);
    EXPECT_EQ(typeOf(h, "Z"), Imf::FLOAT);
    EXPECT_EQ(typeOf(h, "depth.Z"), Imf::HALF); // only the channel named exactly "Z"
    const FlatImage back = readFlatImage(dir + "/half.exr");
    EXPECT_EQ(back.dataWindow(), f.dataWindow());
    EXPECT_EQ(back.displayWindow(), f.displayWindow());
    ASSERT_EQ(back.channelNames(), f.channelNames());
    // Z exact; the others as Imath's half conversion (round to nearest even) gives them.
    EXPECT_EQ(differingValues(back, 2, f, 2), 0u);
    std::size_t rounded = 0;
    for (const int c : {0, 1, 3})
        for (std::size_t p = 0; p < f.pixelCount(); ++p) {
            const float want = float(Imath::half(f.plane(c)[p]));
            EXPECT_EQ(bits(back.plane(c)[p]), bits(want)) << c << " " << p;
            rounded += bits(want) != bits(f.plane(c)[p]);
        }
    EXPECT_GT(rounded, f.pixelCount()); // the test values do not all fit in a half
    // Spot values: 1/3 rounds to 0.333251953125, 1e20 overflows to +inf, 1e-40 flushes to 0.
    FlatImage small(box(0, 0, 2, 0), box(0, 0, 2, 0), {"R"});
    small.plane(0)[0] = 1.0f / 3.0f;
    small.plane(0)[1] = 1e20f;
    small.plane(0)[2] = 1e-40f;
    writeFlatImage(dir + "/small.exr", small, o);
    const FlatImage s = readFlatImage(dir + "/small.exr");
    EXPECT_EQ(s.plane(0)[0], 0.333251953125f);
    EXPECT_EQ(s.plane(0)[1], std::numeric_limits<float>::infinity());
    EXPECT_EQ(s.plane(0)[2], 0.0f);
}

TEST(FlatExr, ChannelsComeInOpenImageIOOrder) {
    const std::string dir = deeptest::scratchDir("FlatExrOrder");
    const FlatImage f =
        sampleImage({"Z", "diffuse.G", "zeta", "B", "a", "A", "diffuse.R", "G", "R", "Y"});
    writeFlatImage(dir + "/order.exr", f);
    const FlatImage back = readFlatImage(dir + "/order.exr");
    // "a" matches "A" case-insensitively and sorts after it by name.
    const std::vector<std::string> want = {"R", "G", "B",    "Y",         "A",
                                           "a", "Z", "zeta", "diffuse.R", "diffuse.G"};
    ASSERT_EQ(back.channelNames(), want);
    for (int c = 0; c < back.channelCount(); ++c)
        EXPECT_EQ(differingValues(back, c, f, f.findChannel(want[std::size_t(c)])), 0u) << want[c];
}

TEST(FlatExr, EveryCompressionIsRecordedAndLosslessWhereOpenExrIs) {
    const std::string dir = deeptest::scratchDir("FlatExrCompression");
    const FlatImage f = sampleImage({"R", "G", "B", "A", "Z"});
    const std::pair<FlatCompression, Imf::Compression> all[] = {
        {FlatCompression::None, Imf::NO_COMPRESSION},
        {FlatCompression::Rle, Imf::RLE_COMPRESSION},
        {FlatCompression::Zips, Imf::ZIPS_COMPRESSION},
        {FlatCompression::Zip, Imf::ZIP_COMPRESSION},
        {FlatCompression::Piz, Imf::PIZ_COMPRESSION},
        {FlatCompression::Pxr24, Imf::PXR24_COMPRESSION},
        {FlatCompression::B44, Imf::B44_COMPRESSION},
        {FlatCompression::B44a, Imf::B44A_COMPRESSION},
        {FlatCompression::Dwaa, Imf::DWAA_COMPRESSION},
        {FlatCompression::Dwab, Imf::DWAB_COMPRESSION}};
    for (const auto& [mine, exr] : all) {
        const std::string path = dir + "/c" + std::to_string(int(exr)) + ".exr";
        FlatWriteOptions o;
        o.compression = mine;
        writeFlatImage(path, f, o);
        EXPECT_EQ(headerOf(path).compression(), exr) << path;
        const FlatImage back = readFlatImage(path);
        ASSERT_EQ(back.channelNames(), f.channelNames());
        EXPECT_EQ(back.dataWindow(), f.dataWindow());
        std::size_t differing = 0;
        for (int c = 0; c < f.channelCount(); ++c) differing += differingValues(back, c, f, c);
        // Float channels: only Pxr24 (24-bit floats) loses precision; B44 and DWA compress
        // half channels only.
        if (exr == Imf::PXR24_COMPRESSION)
            EXPECT_GT(differing, 0u) << path;
        else
            EXPECT_EQ(differing, 0u) << path;
    }
}

TEST(FlatExr, UintIsScaledToUnitRange) {
    const std::string dir = deeptest::scratchDir("FlatExrUint");
    const std::uint32_t v[4] = {0, 4294967295u, 2147483648u, 12345u};
    writeChannel(dir + "/id.exr", Imf::Channel(Imf::UINT), v, 4, 8, 2);
    const FlatImage f = readFlatImage(dir + "/id.exr");
    ASSERT_EQ(f.channelNames(), std::vector<std::string>{"V"});
    EXPECT_EQ(f.plane(0)[0], 0.0f);
    EXPECT_EQ(f.plane(0)[1], 1.0f);
    EXPECT_EQ(f.plane(0)[2], 2147483648.0f * (1.0f / 4294967295.0f));
    EXPECT_EQ(f.plane(0)[3], 12345.0f * (1.0f / 4294967295.0f));
}

TEST(FlatExr, RefusalsNameTheFile) {
    const std::string dir = deeptest::scratchDir("FlatExrRefusals");
    expectError([&] { readFlatImage(dir + "/nope.exr"); }, dir + "/nope.exr", "no such file");
    expectError([&] { readFlatImage(dir); }, dir, "not a regular file (a folder)");
    ASSERT_EQ(::mkfifo((dir + "/pipe.exr").c_str(), 0600), 0);
    expectError([&] { readFlatImage(dir + "/pipe.exr"); }, dir + "/pipe.exr",
                "not a regular file (a pipe, socket or device)");
    std::ofstream(dir + "/text.exr") << "not an image\n";
    expectError([&] { readFlatImage(dir + "/text.exr"); }, dir + "/text.exr",
                "not an OpenEXR file");
    std::ofstream(dir + "/short.exr") << "v/";
    expectError([&] { readFlatImage(dir + "/short.exr"); }, dir + "/short.exr",
                "not an OpenEXR file");
    {
        DeepImage d(box(0, 0, 1, 1), {{"A", ChannelType::Half}});
        const std::uint32_t counts[4] = {1, 0, 2, 1};
        d.setSampleCounts(counts);
        writeDeepImage(dir + "/deep.exr", d);
    }
    expectError([&] { readFlatImage(dir + "/deep.exr"); }, dir + "/deep.exr",
                "is a deep image; a flat image is expected here");
    {
        const std::vector<Imath::half> by(4, Imath::half(0.1f));
        writeChannel(dir + "/yc.exr", Imf::Channel(Imf::HALF, 2, 2), by.data(), 2, 4, 4);
    }
    expectError([&] { readFlatImage(dir + "/yc.exr"); }, dir + "/yc.exr",
                "channel V is sub-sampled (2 x 2)");
    // Damaged files: cut in the middle (OpenEXR's own error, naming the file), and the last chunk
    // gone with its offset table entry zeroed (caught before any pixel is read).
    const FlatImage f = sampleImage({"R", "G", "B", "A"});
    FlatWriteOptions none;
    none.compression = FlatCompression::None;
    writeFlatImage(dir + "/whole.exr", f, none);
    const std::uintmax_t size = std::filesystem::file_size(dir + "/whole.exr");
    std::filesystem::copy_file(dir + "/whole.exr", dir + "/cut.exr");
    std::filesystem::resize_file(dir + "/cut.exr", size / 2);
    expectError([&] { readFlatImage(dir + "/cut.exr"); }, dir + "/cut.exr", "");
    {
        // Uncompressed, one row a chunk: y, byte count, 16 pixels of 4 floats; 10 rows.
        const std::uintmax_t chunk = 8 + 16 * 4 * 4, table = size - 10 * (chunk + 8);
        std::filesystem::copy_file(dir + "/whole.exr", dir + "/gone.exr");
        std::fstream g(dir + "/gone.exr", std::ios::in | std::ios::out | std::ios::binary);
        g.seekp(std::streamoff(table + 8 * 9));
        const char zeros[8] = {};
        g.write(zeros, 8);
        g.close();
        std::filesystem::resize_file(dir + "/gone.exr", size - chunk);
    }
    expectError([&] { readFlatImage(dir + "/gone.exr"); }, dir + "/gone.exr",
                "the file is incomplete or damaged (missing chunks)");
    // The limits: 16 x 10 pixels of 4 channels.
    FlatReadOptions limited;
    limited.limits.maxPixels = 159;
    expectError([&] { readFlatImage(dir + "/whole.exr", limited); }, dir + "/whole.exr",
                "image too large (16 x 10 x 4)");
    limited.limits.maxPixels = 160;
    limited.limits.maxValues = 639;
    expectError([&] { readFlatImage(dir + "/whole.exr", limited); }, dir + "/whole.exr",
                "image too large");
    limited.limits.maxValues = 640;
    EXPECT_EQ(readFlatImage(dir + "/whole.exr", limited).channelCount(), 4);
    // Writing: a folder that does not exist, and a full disk.
    expectError([&] { writeFlatImage(dir + "/no/such/x.exr", f); }, dir + "/no/such/x.exr",
                "cannot write: No such file or directory");
    if (std::filesystem::exists("/dev/full"))
        expectError([&] { writeFlatImage("/dev/full", f); }, "/dev/full",
                    "cannot write: No space left on device");
}

TEST(FlatExr, IsExrFileLooksAtTheMagicNumberOfRegularFiles) {
    const std::string dir = deeptest::scratchDir("FlatExrMagic");
    writeFlatImage(dir + "/flat.exr", sampleImage({"R"}));
    DeepImage d(box(0, 0, 0, 0), {{"A", ChannelType::Half}});
    writeDeepImage(dir + "/deep.exr", d);
    std::ofstream(dir + "/text.exr") << "v/1 is not enough\n";
    ASSERT_EQ(::mkfifo((dir + "/pipe.exr").c_str(), 0600), 0);
    EXPECT_TRUE(isExrFile(dir + "/flat.exr"));
    EXPECT_TRUE(isExrFile(dir + "/deep.exr"));
    EXPECT_FALSE(isExrFile(dir + "/text.exr"));
    EXPECT_FALSE(isExrFile(dir + "/nope.exr"));
    EXPECT_FALSE(isExrFile(dir));
    EXPECT_FALSE(isExrFile(dir + "/pipe.exr")); // and returns: no writer is waited for
}

TEST(FlatExr, AllocateAppliesTheLimits) {
    FlatReadLimits limits;
    limits.maxPixels = 12;
    limits.maxValues = 24;
    const FlatImage ok =
        allocateFlatImage("in.png", box(1, 1, 4, 3), box(0, 0, 9, 9), {"R", "G"}, limits);
    EXPECT_EQ(ok.pixelCount(), 12u);
    EXPECT_EQ(ok.displayWindow(), box(0, 0, 9, 9));
    EXPECT_EQ(ok.at(1, 4, 3), 0.0f);
    expectError(
        [&] {
            allocateFlatImage("in.png", box(1, 1, 4, 3), box(0, 0, 9, 9), {"R", "G", "B"}, limits);
        },
        "in.png", "image too large (4 x 3 x 3)");
    expectError(
        [&] { allocateFlatImage("in.png", box(0, 0, 12, 0), box(0, 0, 9, 9), {"R"}, limits); },
        "in.png", "image too large (13 x 1 x 1)");
    // The defaults: 2^30 pixels, 2^32 values.
    expectError(
        [&] { allocateFlatImage("in.png", box(0, 0, 32768, 32767), box(0, 0, 0, 0), {"R"}); },
        "in.png", "image too large");
    expectError(
        [&] {
            allocateFlatImage("in.png", box(0, 0, 32767, 32767), box(0, 0, 0, 0),
                              {"R", "G", "B", "A", "Z"});
        },
        "in.png", "image too large");
}
