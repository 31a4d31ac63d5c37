// A stable LSD radix sort of records by an unsigned integer key, 8 bits a pass, for the short
// per-pixel arrays of the collapse (hundreds of records, where std::sort's mispredicted
// comparisons dominate). One read of the keys builds every pass's histogram; a pass whose digit
// is the same in every record is skipped. bucketSort gives the same order in fewer passes where
// the records spread evenly in depth. Internal to the library and
// the renderer (namespace detail: not part of the stable API).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace deep::detail {

/// A float's bits as an unsigned key whose order is a total order on floats: it agrees with <
/// on numbers and puts -0 before +0 (NaNs sort outside the numbers by their sign bit).
inline std::uint32_t orderedBits(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

/// The float whose orderedBits are `key`.
inline float orderedFloat(std::uint32_t key) {
    const std::uint32_t b = (key & 0x80000000u) ? (key & 0x7FFFFFFFu) : ~key;
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
}

/// The same key with -0 taken as +0, so that its ties are the ties of ==.
inline std::uint32_t numericOrderBits(float f) {
    return orderedBits(f == 0.0f ? 0.0f : f);
}

/// Sorts `records` by `key(record)` (an unsigned integer), equal keys kept in their order;
/// `scratch` is resized to the records' count.
template <typename T, typename KeyOf>
void radixSort(std::vector<T>& records, std::vector<T>& scratch, KeyOf key) {
    using Key = decltype(key(records.front()));
    constexpr int kPasses = int(sizeof(Key));
    const std::size_t n = records.size();
    if (n < 2) return;
    scratch.resize(n);
    std::array<std::array<std::uint32_t, 256>, kPasses> count{};
    for (const T& r : records) {
        const Key k = key(r);
        for (int p = 0; p < kPasses; ++p) ++count[std::size_t(p)][(k >> (8 * p)) & 0xFFu];
    }
    T* from = records.data();
    T* to = scratch.data();
    for (int p = 0; p < kPasses; ++p) {
        std::array<std::uint32_t, 256>& c = count[std::size_t(p)];
        if (c[(key(from[0]) >> (8 * p)) & 0xFFu] == n) continue; // one digit: nothing moves
        std::uint32_t sum = 0;
        for (std::uint32_t& x : c) {
            const std::uint32_t here = x;
            x = sum;
            sum += here;
        }
        for (std::size_t i = 0; i < n; ++i) to[c[(key(from[i]) >> (8 * p)) & 0xFFu]++] = from[i];
        std::swap(from, to);
    }
    if (from != records.data()) std::copy(from, from + n, records.data());
}

/// The order radixSort(records, scratch, key) gives, in a few passes where the records spread
/// evenly in depth: `value(record)`, a double that never decreases as the key grows (a depth
/// for its orderedBits), puts each record in one of n buckets of equal width, then a stable
/// insertion sort by key moves records only within their buckets. Where a value is not finite,
/// all are equal, or the buckets crowd (the insertion sort's work would pass 8 steps a record),
/// the radix passes instead. `start` is scratch for the buckets.
template <typename T, typename KeyOf, typename ValueOf>
void bucketSort(std::vector<T>& records, std::vector<T>& scratch, std::vector<std::uint32_t>& start,
                KeyOf key, ValueOf value) {
    const std::size_t n = records.size();
    if (n < 2) return;
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    bool numbers = true;
    for (const T& r : records) {
        const double v = value(r);
        numbers = numbers && v == v;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    const double scale = double(n) / (hi - lo);
    if (!numbers || !(hi > lo) || !std::isfinite(hi - lo) || !std::isfinite(scale))
        return radixSort(records, scratch, key);
    // start[0, n]: the buckets' counts, then their starts; start[n + 1 + i]: record i's bucket
    // (computed once; the product is in [0, n], so the signed conversion is exact and cheaper).
    start.assign(2 * n + 1, 0);
    std::uint32_t* of = start.data() + n + 1;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t b =
            std::min(n - 1, std::size_t(std::int64_t((value(records[i]) - lo) * scale)));
        of[i] = std::uint32_t(b);
        ++start[b + 1];
    }
    std::size_t work = 0;
    for (std::size_t b = 1; b <= n; ++b) {
        work += std::size_t(start[b]) * start[b];
        start[b] += start[b - 1];
    }
    if (work > 16 * n) return radixSort(records, scratch, key);
    scratch.resize(n);
    for (std::size_t i = 0; i < n; ++i) scratch[start[of[i]]++] = records[i];
    for (std::size_t a = 1; a < n; ++a) {
        if (!(key(scratch[a]) < key(scratch[a - 1]))) continue;
        T r = scratch[a];
        const auto k = key(r);
        std::size_t b = a;
        for (; b > 0 && k < key(scratch[b - 1]); --b) scratch[b] = scratch[b - 1];
        scratch[b] = r;
    }
    records.swap(scratch);
}

} // namespace deep::detail
