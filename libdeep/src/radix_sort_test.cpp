// radix_sort.h: the order std::stable_sort gives, for 32- and 64-bit keys, with ties, with digits
// shared by every record (skipped passes) and for 0, 1 and 2 records; bucketSort: the same order
// on spread, crowded, tied and signed-zero depths and where a depth is not a number.
#include "deep/radix_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

using deep::detail::bucketSort;
using deep::detail::orderedBits;
using deep::detail::radixSort;

namespace {

template <typename Key>
void expectStableOrder(std::vector<std::pair<Key, int>> records) {
    std::vector<std::pair<Key, int>> expected = records, scratch;
    std::stable_sort(expected.begin(), expected.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    radixSort(records, scratch, [](const std::pair<Key, int>& r) { return r.first; });
    EXPECT_EQ(records, expected);
}

} // namespace

TEST(RadixSort, SortsAsStableSortDoes) {
    std::mt19937_64 rng(7);
    for (const std::size_t n : {0u, 1u, 2u, 3u, 64u, 240u, 5000u}) {
        std::vector<std::pair<std::uint64_t, int>> wide;
        std::vector<std::pair<std::uint32_t, int>> narrow, fewKeys, sharedDigits;
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint64_t r = rng();
            wide.emplace_back(r, int(i));
            narrow.emplace_back(std::uint32_t(r), int(i));
            fewKeys.emplace_back(std::uint32_t(r % 5), int(i)); // many ties
            sharedDigits.emplace_back(0x3F800000u | std::uint32_t(r & 0x0F00FFu), int(i));
        }
        expectStableOrder(wide);
        expectStableOrder(narrow);
        expectStableOrder(fewKeys);
        expectStableOrder(sharedDigits);
    }
}

namespace {

// Depths sorted by their orderedBits, bucketed by their value: radixSort's order (stable).
void expectRadixOrder(const std::vector<float>& depths) {
    std::vector<std::pair<std::uint32_t, int>> records, expected, scratch;
    for (std::size_t i = 0; i < depths.size(); ++i)
        records.emplace_back(orderedBits(depths[i]), int(i));
    expected = records;
    const auto key = [](const std::pair<std::uint32_t, int>& r) { return r.first; };
    radixSort(expected, scratch, key);
    std::vector<std::uint32_t> buckets;
    bucketSort(records, scratch, buckets, key, [&](const std::pair<std::uint32_t, int>& r) {
        return double(depths[std::size_t(r.second)]);
    });
    EXPECT_EQ(records, expected);
}

} // namespace

TEST(BucketSort, GivesTheRadixOrder) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (const std::size_t n : {0u, 1u, 2u, 3u, 64u, 240u, 5000u}) {
        std::vector<float> spread, tied, crowded, zeros;
        for (std::size_t i = 0; i < n; ++i) {
            spread.push_back(1.0f + 3.0f * unit(rng));
            tied.push_back(float(int(unit(rng) * 4.0f)));                            // many ties
            crowded.push_back(i % 50 ? 1.0f + 1e-6f * unit(rng) : 1e6f * unit(rng)); // one bucket
            zeros.push_back(i % 3 == 0 ? -0.0f : i % 3 == 1 ? 0.0f : -unit(rng));    // -0 before +0
        }
        expectRadixOrder(spread);
        expectRadixOrder(tied);
        expectRadixOrder(crowded);
        expectRadixOrder(zeros);
        if (n > 2) {
            spread[1] = std::nanf("");
            expectRadixOrder(spread);
            spread[1] = INFINITY;
            expectRadixOrder(spread);
        }
    }
}
