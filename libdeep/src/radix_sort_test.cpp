// radix_sort.h: the order std::stable_sort gives, for 32- and 64-bit keys, with ties, with digits
// shared by every record (skipped passes) and for 0, 1 and 2 records.
#include "radix_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>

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
