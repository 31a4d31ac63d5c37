// The deep scanline writer against OpenEXR's own: an uncompressed file it writes is the file
// OpenEXR's DeepScanLineOutputFile writes from the same header and samples, byte for byte, and
// OpenEXR reads its ZIPS files (any level, written in blocks) back to the samples it stores.
#include "compare.h"
#include "deep_builder.h"
#include "test_data.h"

#include <deep/crop.h>
#include <deep/deep_stream.h>
#include <deep/exr_io.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

using namespace deep;

namespace {

// Every sample of every channel of a deep scanline file, as OpenEXR's C++ reader decodes it.
struct Decoded {
    Imf::Header header;
    std::vector<unsigned> counts;
    std::vector<std::string> names;
    std::vector<Imf::PixelType> types;
    std::vector<std::vector<char>> values; // per channel, the samples in pixel order
};

Decoded decode(const std::string& path) {
    Imf::DeepScanLineInputFile in(path.c_str());
    Decoded d;
    d.header = in.header();
    const Imath::Box2i dw = d.header.dataWindow();
    const long w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    d.counts.resize(std::size_t(w * h));
    Imf::DeepFrameBuffer fb;
    char* countBase = reinterpret_cast<char*>(d.counts.data()) -
                      (dw.min.x + dw.min.y * w) * long(sizeof(unsigned));
    fb.insertSampleCountSlice(
        Imf::Slice(Imf::UINT, countBase, sizeof(unsigned), sizeof(unsigned) * std::size_t(w)));
    // Slices point at per-pixel pointer tables filled once the counts are known.
    std::vector<std::vector<char*>> pointers;
    for (auto it = d.header.channels().begin(); it != d.header.channels().end(); ++it) {
        d.names.push_back(it.name());
        d.types.push_back(it.channel().type);
        pointers.emplace_back(d.counts.size());
        const std::size_t bytes = it.channel().type == Imf::HALF ? 2 : 4;
        fb.insert(it.name(), Imf::DeepSlice(it.channel().type,
                                            reinterpret_cast<char*>(pointers.back().data() -
                                                                    (dw.min.x + dw.min.y * w)),
                                            sizeof(char*), sizeof(char*) * std::size_t(w), bytes));
    }
    in.setFrameBuffer(fb);
    in.readPixelSampleCounts(dw.min.y, dw.max.y);
    std::size_t total = 0;
    for (unsigned c : d.counts) total += c;
    for (std::size_t c = 0; c < d.names.size(); ++c) {
        const std::size_t bytes = d.types[c] == Imf::HALF ? 2 : 4;
        d.values.emplace_back(total * bytes);
        std::size_t at = 0;
        for (std::size_t p = 0; p < d.counts.size(); ++p) {
            pointers[c][p] = d.values[c].data() + at * bytes;
            at += d.counts[p];
        }
    }
    in.readPixels(dw.min.y, dw.max.y);
    return d;
}

// The same samples written by OpenEXR's DeepScanLineOutputFile with `d`'s header.
void writeWithOpenExr(const std::string& path, Decoded& d) {
    const Imath::Box2i dw = d.header.dataWindow();
    const long w = dw.max.x - dw.min.x + 1;
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT,
                                         reinterpret_cast<char*>(d.counts.data()) -
                                             (dw.min.x + dw.min.y * w) * long(sizeof(unsigned)),
                                         sizeof(unsigned), sizeof(unsigned) * std::size_t(w)));
    std::vector<std::vector<char*>> pointers;
    for (std::size_t c = 0; c < d.names.size(); ++c) {
        const std::size_t bytes = d.types[c] == Imf::HALF ? 2 : 4;
        pointers.emplace_back(d.counts.size());
        std::size_t at = 0;
        for (std::size_t p = 0; p < d.counts.size(); ++p) {
            pointers.back()[p] = d.values[c].data() + at * bytes;
            at += d.counts[p];
        }
        fb.insert(d.names[c], Imf::DeepSlice(d.types[c],
                                             reinterpret_cast<char*>(pointers.back().data() -
                                                                     (dw.min.x + dw.min.y * w)),
                                             sizeof(char*), sizeof(char*) * std::size_t(w), bytes));
    }
    Imf::Header header = d.header;
    Imf::DeepScanLineOutputFile out(path.c_str(), header, 1);
    out.setFrameBuffer(fb);
    out.writePixels(dw.max.y - dw.min.y + 1);
}

std::string bytesOf(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Volumes, points, empty pixels, masks and flags, a half and a uint channel.
DeepImage mixedImage() {
    std::mt19937 rng(19);
    std::vector<std::vector<deeptest::S>> pixels(37 * 23);
    for (auto& px : pixels) {
        const int n = int(rng() % 5);
        for (int k = 0; k < n; ++k) {
            deeptest::S s;
            s.zf = float(rng() % 1000) / 10.0f;
            s.zb = rng() % 2 ? s.zf : s.zf + float(rng() % 100) / 7.0f;
            s.a = float(rng() % 1000) / 999.0f;
            s.r = s.a * 0.5f;
            s.g = s.a * 0.25f;
            s.mask = rng() % 3 ? 0 : (Mask(rng()) << 32 | rng());
            s.flags = rng() % 4 == 0 ? 1u : 0u;
            px.push_back(s);
        }
    }
    DeepImage image = deeptest::makeImage(37, 23, pixels);
    const int y = image.addChannel({"Y", ChannelType::Half, ChannelRole::Color, -1});
    const int id = image.addChannel({"id", ChannelType::Uint, ChannelRole::Id, -1});
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        image.channelData(y)[i] = float(Imath::half(float(i % 97) / 13.0f));
        image.uintData(id)[i] = std::uint32_t(i * 2654435761u);
    }
    return image;
}

TEST(ScanlineChunkWriter, UncompressedFileIsOpenExrsByteForByte) {
    const std::string dir = deeptest::scratchDir("chunk_writer_none");
    WriteOptions wo;
    wo.compression = Compression::None;
    writeDeepImage(dir + "/ours.exr", mixedImage(), wo);
    Decoded d = decode(dir + "/ours.exr");
    ASSERT_EQ(d.names.size(), 11u); // A B G R Y Z ZBack, two mask words, flags, id
    writeWithOpenExr(dir + "/openexr.exr", d);
    const std::string ours = bytesOf(dir + "/ours.exr"), theirs = bytesOf(dir + "/openexr.exr");
    ASSERT_GT(ours.size(), 1000u);
    EXPECT_TRUE(ours == theirs) << ours.size() << " bytes against OpenEXR's " << theirs.size();
}

TEST(ScanlineChunkWriter, OpenExrReadsZipsAtEveryLevelWrittenInBlocks) {
    const std::string dir = deeptest::scratchDir("chunk_writer_zips");
    const DeepImage image = mixedImage();
    WriteOptions none;
    none.compression = Compression::None;
    writeDeepImage(dir + "/none.exr", image, none);
    const Decoded reference = decode(dir + "/none.exr");
    for (int level : {1, 4, 9}) {
        WriteOptions wo;
        wo.zipLevel = level;
        const std::string path = dir + "/zips" + std::to_string(level) + ".exr";
        {
            DeepRowWriter writer(path, image.dataWindow(), image.displayWindow(), wo);
            for (int y0 = 0; y0 < image.height(); y0 += 5) {
                const int y1 = std::min(image.height() - 1, y0 + 4);
                writer.writeRows(cropBox(image, Box2i({0, y0}, {image.width() - 1, y1})));
            }
            writer.finish();
        }
        const Decoded d = decode(path);
        EXPECT_EQ(d.header.compression(), Imf::ZIPS_COMPRESSION);
        EXPECT_EQ(d.counts, reference.counts) << "level " << level;
        EXPECT_EQ(d.names, reference.names);
        EXPECT_EQ(d.values, reference.values) << "level " << level;
        EXPECT_EQ(deeptest::bitDifference(readDeepImage(path), readDeepImage(dir + "/none.exr")),
                  "");
        EXPECT_LT(bytesOf(path).size(), bytesOf(dir + "/none.exr").size());
    }
}

} // namespace
