// The header pre-scan (libdeep/src/exr_prescan.cpp): every claim an OpenEXR header makes is checked
// against the file's bytes before OpenEXR's C++ API (which allocates what headers claim) reads it.
// Hand-built headers, one rule each; each must be refused with a message naming the file and the
// rule, through the public entry points.
#include "deep_builder.h"
#include "test_data.h"

#include <deep/error.h>
#include <deep/exr_io.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/stat.h>

using namespace deep;

namespace {

std::string le32(std::uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[std::size_t(i)] = char((v >> (8 * i)) & 0xff);
    return s;
}

constexpr std::int64_t kOwnSize = INT64_MIN;

// "name\0type\0" + size + value; `size` (any int32) overrides the value's length.
std::string attribute(const std::string& name, const std::string& type, const std::string& value,
                      std::int64_t size = kOwnSize) {
    return name + '\0' + type + '\0' +
           le32(std::uint32_t(size != kOwnSize ? size : std::int64_t(value.size()))) + value;
}

std::string box(int x0, int y0, int x1, int y1) {
    return le32(x0) + le32(y0) + le32(x1) + le32(y1);
}

std::string chlist(const std::string& channel) {
    // name\0, pixel type FLOAT (2), pLinear + 3 reserved, x and y sampling 1, then the end.
    return channel + '\0' + le32(2) + std::string(4, '\0') + le32(1) + le32(1) + '\0';
}

// A single-part deep scanline header with the given extra attributes, `lines` lines tall.
std::string header(const std::string& extra, int lines = 1) {
    return le32(20000630) + le32(2 | 0x800) + attribute("channels", "chlist", chlist("Z")) +
           attribute("compression", "compression", std::string(1, '\0')) +
           attribute("dataWindow", "box2i", box(0, 0, 0, lines - 1)) +
           attribute("displayWindow", "box2i", box(0, 0, 0, lines - 1)) +
           attribute("lineOrder", "lineOrder", std::string(1, '\0')) +
           attribute("pixelAspectRatio", "float", le32(0x3f800000)) +
           attribute("screenWindowCenter", "v2f", std::string(8, '\0')) +
           attribute("screenWindowWidth", "float", le32(0x3f800000)) +
           attribute("type", "string", "deepscanline") + attribute("version", "int", le32(1)) +
           attribute("chunkCount", "int", le32(std::uint32_t(lines))) + extra + '\0';
}

std::string write(const std::string& name, const std::string& bytes) {
    const std::string path = deeptest::scratchDir("prescan") + "/" + name;
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return path;
}

std::string refusal(const std::string& path) {
    try {
        listParts(path);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

#define EXPECT_REFUSED(path, words)                                                                \
    do {                                                                                           \
        const std::string m = refusal(path);                                                       \
        EXPECT_EQ(m.find(path), 0u) << m;                                                          \
        EXPECT_NE(m.find(words), std::string::npos) << m;                                          \
    } while (0)

TEST(Prescan, AGoodHandBuiltHeaderPassesTheScan) {
    // Header, an offset table of one chunk, and that chunk: one line of one pixel, no sample.
    const std::string head = header("");
    auto le64 = [](std::uint64_t v) {
        return le32(std::uint32_t(v)) + le32(std::uint32_t(v >> 32));
    };
    // y, count table bytes, packed and unpacked sample bytes, the (cumulative) count table.
    const std::string chunk = le32(0) + le64(4) + le64(0) + le64(0) + le32(0);
    const std::uint64_t at = head.size() + 8;
    std::string table(8, '\0');
    std::memcpy(table.data(), &at, 8);
    const std::string path = write("good.exr", head + table + chunk);
    ASSERT_EQ(refusal(path), "");
    EXPECT_EQ(readDeepImage(path).sampleCount(), 0u);
}

TEST(Prescan, AnAttributeLargerThanTheFile) {
    EXPECT_REFUSED(write("big.exr", header(attribute("note", "string", "x", 1 << 30))),
                   "attribute 'note' claims 1073741824 bytes, more than the");
    EXPECT_REFUSED(write("negative.exr", header(attribute("note", "string", "", -4))),
                   "attribute 'note' has a negative size");
}

TEST(Prescan, AFixedSizeTypeOfTheWrongSize) {
    EXPECT_REFUSED(write("int.exr", header(attribute("count", "int", le32(1) + "xxxx"))),
                   "attribute 'count' of type int has 8 bytes, not 4");
    EXPECT_REFUSED(write("v2f.exr", header(attribute("centre", "v2f", "abc"))),
                   "attribute 'centre' of type v2f has 3 bytes, not 8");
}

TEST(Prescan, AChannelListThatDoesNotFillItsSize) {
    const std::string list = chlist("R");
    EXPECT_REFUSED(write("short.exr", header(attribute("extra", "chlist", list + "pad"))),
                   "channel list shorter than its size");
    EXPECT_REFUSED(
        write("long.exr",
              header(attribute("extra", "chlist", list, std::int64_t(list.size()) - 5) + "12345")),
        "channel list longer than its size");
}

TEST(Prescan, APreviewLargerThanItsBytes) {
    EXPECT_REFUSED(write("preview.exr", header(attribute("preview", "preview",
                                                         le32(65535) + le32(65535) + "rgba"))),
                   "a 65535x65535 preview in 12 bytes");
}

TEST(Prescan, AStringVectorWithAStringLongerThanItself) {
    EXPECT_REFUSED(
        write("strings.exr", header(attribute("views", "stringvector",
                                              le32(4) + "left" + le32(1000000000) + "r"))),
        "a string longer than the attribute");
}

TEST(Prescan, ANameThatNeverEnds) {
    EXPECT_REFUSED(write("name.exr", header(std::string(40, 'n'))), "longer than 31 characters");
}

TEST(Prescan, AnOffsetTableLargerThanTheFile) {
    // 2^28 lines: 2 GB of offset table that OpenEXR would allocate, in a file of a few hundred
    // bytes.
    EXPECT_REFUSED(
        write("table.exr", header("", 1 << 28)),
        "the offset tables need 268435456 entries (2147483648 bytes), more than the 0 bytes left");
}

TEST(Prescan, FoldersPipesAndDevicesAreNotFiles) {
    const std::string dir = deeptest::scratchDir("prescan_special");
    EXPECT_REFUSED(dir, "not a regular file (a folder)");
    const std::string pipe = dir + "/pipe.exr";
    ASSERT_EQ(::mkfifo(pipe.c_str(), 0600), 0);
    EXPECT_REFUSED(pipe,
                   "not a regular file (a pipe, socket or device)"); // and no wait for a writer
    EXPECT_REFUSED(std::string("/dev/null"), "not a regular file");
}

TEST(Prescan, EveryFileTheLibraryWritesPassesTheScan) {
    const std::string dir = deeptest::scratchDir("prescan_written");
    const DeepImage img =
        deeptest::makeImage(3, 2, {{{1, 2, 0.5f, 0, 0, 0.5f, 3, 1}}, {}, {{1, 1, 0, 0, 0, 1}}});
    for (bool tiled : {false, true})
        for (Compression c : {Compression::None, Compression::Rle, Compression::Zips}) {
            WriteOptions wo;
            wo.tiled = tiled;
            wo.compression = c;
            wo.tileWidth = wo.tileHeight = 2;
            const std::string path = dir + "/" + toString(c) + (tiled ? "_tiled" : "") + ".exr";
            writeDeepImage(path, img, wo);
            EXPECT_EQ(refusal(path), "") << path;
            EXPECT_EQ(readDeepImage(path).sampleCount(), img.sampleCount()) << path;
        }
}

} // namespace
