// Damaged, truncated, bit-flipped, hostile and wrong files: every failure is a deep::Error naming
// the file, never a crash, a hang or an unbounded allocation. Run under AddressSanitizer too.
#include "test_data.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/image_stats.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfPartType.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>

using namespace deep;
namespace fs = std::filesystem;

namespace {

std::vector<char> slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void spit(const std::string& path, const char* data, std::size_t n) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(data, std::streamsize(n));
}

void expectNames(const Error& e, const std::string& path) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos)
        << "message does not name the file: " << e.what();
}

// Reads every part of `path` (and the sample counts of every deep part). Returns how many parts
// were read; every failure must be a deep::Error naming the file.
int readEverything(const std::string& path) {
    int read = 0;
    try {
        const std::vector<PartInfo> parts = listParts(path);
        for (const PartInfo& p : parts) {
            ReadOptions ro;
            ro.part = p.index;
            try {
                const DeepImage image = readDeepImage(path, ro);
                const ImageStats s = computeStats(image);
                EXPECT_EQ(s.samples, image.sampleCount());
                ++read;
            } catch (const Error& e) {
                expectNames(e, path);
            }
            if (!p.deep) continue;
            try {
                const DeepCounts c = readSampleCounts(path, ro);
                EXPECT_EQ(c.counts.size(),
                          std::size_t(c.dataWindow.max.x - c.dataWindow.min.x + 1) *
                              std::size_t(c.dataWindow.max.y - c.dataWindow.min.y + 1));
            } catch (const Error& e) {
                expectNames(e, path);
            }
        }
    } catch (const Error& e) {
        expectNames(e, path);
    }
    return read;
}

// One test for all of damaged/ (a process per file would cost more than the reading): each file
// is named on stdout before it is read, so a crash points at it.
TEST(Damaged, EveryDamagedFileIsRefusedWithItsNameNeverACrash) {
    const std::vector<std::string> files = deeptest::damagedFiles();
    std::vector<std::string> readable;
    for (const std::string& f : files) {
        std::cout << "[ damaged  ] " << fs::path(f).filename().string() << std::endl;
        SCOPED_TRACE(f);
        if (readEverything(f)) readable.push_back(f);
    }
    // Readable is allowed (the damage may be in what libdeep does not read), but recorded.
    for (const auto& f : readable) std::cout << "[ damaged  ] readable: " << f << "\n";
    std::cout << "[ damaged  ] " << files.size() << " files, " << readable.size() << " readable\n";
    RecordProperty("readable", int(readable.size()));
}

TEST(Damaged, ThereAreDamagedFiles) {
    EXPECT_GT(deeptest::damagedFiles().size(), 100u);
}

const char* kCutFiles[] = {"opendcx/dcx_random.exr",
                           "oiio/testsuite_oiiotool-deep_src_deepalpha.exr",
                           "openexr/11.deep.exr",
                           "oiio/testsuite_iinfo_src_tinydeep.exr",
                           "openexr-images/Stereo_Trunks.exr",
                           "exrflatten/sample3a.exr"};

TEST(Damaged, TruncatedCopiesFailCleanly) {
    const std::string dir = deeptest::scratchDir("damaged_truncated");
    for (const char* rel : kCutFiles) {
        const std::vector<char> bytes = slurp(deeptest::sharedData(rel));
        ASSERT_GT(bytes.size(), 100u) << rel;
        const std::size_t n = bytes.size();
        for (std::size_t cut : {n / 10, n / 2, n * 9 / 10, n - 1}) {
            const std::string path =
                dir + "/cut_" + std::to_string(cut) + "_" + fs::path(rel).filename().string();
            spit(path, bytes.data(), cut);
            const int read = readEverything(path);
            std::cout << "[ damaged  ] " << rel << " cut to " << cut << " of " << n
                      << " bytes: " << read << " part(s) readable\n";
            // A file missing its second half cannot give every part back.
            if (cut <= n / 2)
                EXPECT_LT(read, int(listParts(deeptest::sharedData(rel)).size())) << path;
        }
    }
}

TEST(Damaged, BitFlippedCopiesFailCleanly) {
    const std::string dir = deeptest::scratchDir("damaged_flipped");
    std::mt19937 rng(4242);
    int refused = 0, readable = 0;
    for (const char* rel : {kCutFiles[0], kCutFiles[1], kCutFiles[2]}) {
        const std::vector<char> original = slurp(deeptest::sharedData(rel));
        for (int variant = 0; variant < 40; ++variant) {
            std::vector<char> bytes = original;
            // Half the variants hit the header (attributes, windows, channel list), half anywhere.
            const std::size_t range =
                variant % 2 ? bytes.size() : std::min<std::size_t>(bytes.size(), 400);
            const int flips = 1 + int(rng() % 4);
            for (int k = 0; k < flips; ++k) bytes[rng() % range] ^= char(1u << (rng() % 8));
            const std::string path =
                dir + "/flip" + std::to_string(variant) + "_" + fs::path(rel).filename().string();
            spit(path, bytes.data(), bytes.size());
            (readEverything(path) ? readable : refused)++;
        }
    }
    std::cout << "[ damaged  ] bit flips: " << refused << " refused, " << readable << " readable\n";
    EXPECT_GT(refused, 0);
}

TEST(Damaged, FlatNonExrAndMissingFilesGiveClearErrors) {
    const std::string flat = deeptest::sharedData("openexr-images/LowResLeftView_composited.exr");
    try {
        readDeepImage(flat);
        ADD_FAILURE() << "a flat image was read as deep";
    } catch (const Error& e) {
        expectNames(e, flat);
        EXPECT_NE(std::string(e.what()).find("not a deep image"), std::string::npos) << e.what();
    }
    const std::string dir = deeptest::scratchDir("damaged_wrong");
    const std::string text = dir + "/notes.exr";
    spit(text, "this is a text file, not an OpenEXR file\n", 41);
    const std::string missing = dir + "/no_such_file.exr";
    for (const std::string& path : {text, missing}) {
        EXPECT_THROW(listParts(path), Error);
        try {
            readDeepImage(path);
            ADD_FAILURE() << path << " was read";
        } catch (const Error& e) {
            expectNames(e, path);
            const std::string m = e.what();
            if (path == missing)
                EXPECT_NE(m.find("No such file"), std::string::npos) << m;
            else
                EXPECT_NE(m.find("not an image file"), std::string::npos) << m;
        }
    }
}

std::string limitError(const std::string& path, const ReadLimits& limits) {
    ReadOptions ro;
    ro.limits = limits;
    try {
        readDeepImage(path, ro);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(Damaged, ReadLimitsRefuseAtTheBoundary) {
    // dcx_random: 32x32 pixels, 3060 samples, at most 6 a pixel, 4 channels besides depth and
    // masks: 3060 * (4 + 4 + 8 + 4 + 4 * 4) = 110160 bytes in memory, and 1024 * (4 + 8) = 12288
    // for each pixel's count and offset: 122448.
    const std::string path = deeptest::sharedData("opendcx/dcx_random.exr");
    ReadLimits exact;
    exact.maxPixels = 1024;
    exact.maxSamplesPerPixel = 6;
    exact.maxTotalSamples = 3060;
    exact.maxBytes = 122448;
    EXPECT_EQ(limitError(path, exact), "");

    ReadLimits l = exact;
    l.maxPixels = 1023;
    EXPECT_NE(limitError(path, l).find("over the limit of 1023 pixels"), std::string::npos)
        << limitError(path, l);
    l = exact;
    l.maxSamplesPerPixel = 5;
    EXPECT_NE(limitError(path, l).find("a pixel claims 6 samples, over the limit of 5"),
              std::string::npos)
        << limitError(path, l);
    l = exact;
    l.maxTotalSamples = 3059;
    EXPECT_NE(limitError(path, l).find("3060 samples, over the limit of 3059"), std::string::npos)
        << limitError(path, l);
    l = exact;
    l.maxBytes = 122447;
    EXPECT_NE(limitError(path, l).find("need 122448 bytes with the counts of its 1024 pixels, over "
                                       "the limit of 122447 bytes"),
              std::string::npos)
        << limitError(path, l);
    for (const std::string& m : {limitError(path, l)}) EXPECT_EQ(m.find(path), 0u) << m;
    // The window alone: 1024 pixels need 12288 bytes of counts and offsets before any sample.
    l = exact;
    l.maxBytes = 12287;
    EXPECT_NE(limitError(path, l).find("data window of 32x32 pixels needs 12288 bytes of sample "
                                       "counts and offsets, over the limit of 12287 bytes"),
              std::string::npos)
        << limitError(path, l);
}

// A small file whose sample count tables claim 8 billion samples (a million a pixel): refused by
// the limits from the counts alone. Had libdeep allocated first, it would need 160 GB.
TEST(Damaged, HostileSampleCountsAreRefusedBeforeAllocating) {
    const std::string dir = deeptest::scratchDir("damaged_hostile");
    const int w = 500, h = 16; // 5e8 samples a line: OpenEXRCore refuses 2^31 bytes a chunk
    const std::string path = dir + "/hostile.exr";
    {
        const Box2i dw(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1));
        Imf::Header header(dw, dw);
        header.setType(Imf::DEEPSCANLINE);
        header.compression() = Imf::NO_COMPRESSION;
        header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
        std::vector<unsigned> counts(std::size_t(w) * h, 1);
        std::vector<float> z(counts.size(), 1.0f);
        std::vector<char*> ptrs;
        for (auto& v : z) ptrs.push_back(reinterpret_cast<char*>(&v));
        Imf::DeepFrameBuffer fb;
        fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()),
                                             sizeof(unsigned), sizeof(unsigned) * w));
        fb.insert("Z", Imf::DeepSlice(Imf::FLOAT, reinterpret_cast<char*>(ptrs.data()),
                                      sizeof(char*), sizeof(char*) * w, sizeof(float)));
        Imf::DeepScanLineOutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(h);
    }
    ASSERT_EQ(readDeepImage(path).sampleCount(), std::size_t(w) * h);
    // Each line's table holds the running counts 1, 2, ..., w; make them 1e6, 2e6, ..., w * 1e6.
    std::vector<char> bytes = slurp(path);
    std::vector<std::int32_t> table(w);
    for (int i = 0; i < w; ++i) table[std::size_t(i)] = i + 1;
    int patched = 0;
    for (std::size_t at = 0; at + table.size() * 4 <= bytes.size(); ++at) {
        if (std::memcmp(&bytes[at], table.data(), table.size() * 4) != 0) continue;
        for (int i = 0; i < w; ++i) {
            const std::int32_t v = (i + 1) * 1000000;
            std::memcpy(&bytes[at + std::size_t(i) * 4], &v, 4);
        }
        // The chunk header before the table: y, table size, packed size, unpacked size. The
        // unpacked size is made to agree with the table, so OpenEXR accepts the counts.
        const std::uint64_t unpacked = std::uint64_t(w) * 1000000 * sizeof(float);
        std::memcpy(&bytes[at - 8], &unpacked, 8);
        ++patched;
    }
    ASSERT_EQ(patched, h);
    spit(path, bytes.data(), bytes.size());

    const std::string total = limitError(path, ReadLimits{});
    EXPECT_NE(total.find("the part claims 8000000000 samples, over the limit of 2147483648"),
              std::string::npos)
        << total;
    ReadLimits manySamples;
    manySamples.maxTotalSamples = ~std::uint64_t(0);
    const std::string bytesMessage = limitError(path, manySamples);
    EXPECT_NE(bytesMessage.find("8000000000 samples need 160000096000 bytes with the counts of its "
                                "8000 pixels, over the limit of"),
              std::string::npos)
        << bytesMessage;
    ReadLimits perPixel;
    perPixel.maxSamplesPerPixel = 999999;
    EXPECT_NE(limitError(path, perPixel).find("a pixel claims 1000000 samples"), std::string::npos);
}

} // namespace
