#include "zip_chunk.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace deep::detail {
namespace {

// OpenEXR's ZIP preprocessing as the file format describes it: even-indexed bytes first, then
// odd-indexed ones, then each byte replaced by its difference to the previous one plus 128.
std::vector<unsigned char> predictZip(const std::vector<unsigned char>& raw) {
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
    for (std::size_t n : {255, 256, 1000, 4097}) sizes.push_back(n);
    for (std::size_t n : sizes) {
        std::vector<unsigned char> raw(n);
        for (auto& b : raw) b = static_cast<unsigned char>(rng());
        std::vector<unsigned char> work = predictZip(raw), out(n, 0xAB);
        unpredictZip(work.data(), n, out.data());
        EXPECT_EQ(out, raw) << "n = " << n;
    }
}

TEST(ZipChunk, UnpredictOfConstantDifferences) {
    // 128 is a zero difference: the split halves hold the first byte repeated.
    std::vector<unsigned char> work = {10, 128, 128, 128, 128};
    std::vector<unsigned char> out(5);
    unpredictZip(work.data(), 5, out.data());
    EXPECT_EQ(out, (std::vector<unsigned char>{10, 10, 10, 10, 10}));
}

} // namespace
} // namespace deep::detail
