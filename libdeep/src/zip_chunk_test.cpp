#include "zip_chunk.h"

#include <gtest/gtest.h>
#include <libdeflate.h>

#include <random>
#include <vector>

namespace deep::detail {
namespace {

// OpenEXR's ZIP preprocessing as the file format describes it: even-indexed bytes first, then
// odd-indexed ones, then each byte replaced by its difference to the previous one plus 128.
std::vector<unsigned char> referencePredict(const std::vector<unsigned char>& raw) {
    std::vector<unsigned char> split;
    for (std::size_t i = 0; i < raw.size(); i += 2) split.push_back(raw[i]);
    for (std::size_t i = 1; i < raw.size(); i += 2) split.push_back(raw[i]);
    std::vector<unsigned char> out(split.size());
    for (std::size_t i = 0; i < split.size(); ++i)
        out[i] = i == 0 ? split[0] : static_cast<unsigned char>(split[i] - split[i - 1] + 128);
    return out;
}

TEST(ZipChunk, UnpredictInvertsThePreprocessingForOddAndEvenSizes) {
    std::mt19937 rng(7);
    std::vector<std::size_t> sizes;
    for (std::size_t n = 0; n < 70; ++n) sizes.push_back(n);
    for (std::size_t n : {95, 96, 97, 127, 128, 129, 255, 256, 1000, 4097, 100003})
        sizes.push_back(n);
    for (std::size_t n : sizes) {
        std::vector<unsigned char> raw(n);
        for (auto& b : raw) b = static_cast<unsigned char>(rng());
        const std::vector<unsigned char> predicted = referencePredict(raw);
        std::vector<unsigned char> work = predicted, out(n, 0xAB);
        unpredictZip(work.data(), n, out.data());
        EXPECT_EQ(out, raw) << "n = " << n;
        EXPECT_EQ(work, predicted) << "n = " << n;
    }
}

TEST(ZipChunk, UnpredictOfConstantDifferences) {
    // 128 is a zero difference: the split halves hold the first byte repeated.
    std::vector<unsigned char> work = {10, 128, 128, 128, 128};
    std::vector<unsigned char> out(5);
    unpredictZip(work.data(), 5, out.data());
    EXPECT_EQ(out, (std::vector<unsigned char>{10, 10, 10, 10, 10}));
}

TEST(ZipChunk, PredictMatchesTheFormatsPreprocessing) {
    std::mt19937 rng(11);
    for (std::size_t n : {0, 1, 2, 3, 8, 9, 255, 4097}) {
        std::vector<unsigned char> raw(n);
        for (auto& b : raw) b = static_cast<unsigned char>(rng());
        std::vector<unsigned char> out(n, 0xAB);
        predictZip(raw.data(), n, out.data());
        EXPECT_EQ(out, referencePredict(raw)) << "n = " << n;
    }
}

TEST(ZipChunk, CompressedChunkInflatesToThePreprocessedBytes) {
    // Smooth data compresses; the zlib stream inflates to what unpredictZip turns back into it.
    std::vector<unsigned char> raw(10000);
    for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<unsigned char>(i / 40);
    std::vector<unsigned char> work;
    for (int level : {1, 4, 9}) {
        std::vector<unsigned char> packed = raw;
        const std::size_t size = compressZip(packed.data(), packed.size(), level, work);
        ASSERT_GT(size, 0u);
        EXPECT_LT(size, raw.size() / 10);
        packed.resize(size);
        std::vector<unsigned char> inflated(raw.size()), back(raw.size());
        std::size_t got = 0;
        libdeflate_decompressor* d = libdeflate_alloc_decompressor();
        EXPECT_EQ(libdeflate_zlib_decompress(d, packed.data(), packed.size(), inflated.data(),
                                             inflated.size(), &got),
                  LIBDEFLATE_SUCCESS);
        libdeflate_free_decompressor(d);
        EXPECT_EQ(got, raw.size());
        unpredictZip(inflated.data(), raw.size(), back.data());
        EXPECT_EQ(back, raw) << "level " << level;
    }
    // Random bytes do not shrink: stored raw; so is an empty part.
    std::mt19937 rng(5);
    for (auto& b : raw) b = static_cast<unsigned char>(rng());
    EXPECT_EQ(compressZip(raw.data(), raw.size(), 4, work), 0u);
    EXPECT_EQ(compressZip(raw.data(), 0, 4, work), 0u);
}

} // namespace
} // namespace deep::detail
