#include "defocus_cells.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {
namespace {

// Bits set in a byte (a table: the portable build has no popcount instruction).
constexpr std::array<std::uint8_t, 256> makePop8() {
    std::array<std::uint8_t, 256> t{};
    for (int i = 0; i < 256; ++i)
        t[std::size_t(i)] = std::uint8_t((i & 1) + t[std::size_t(i >> 1)]);
    return t;
}
constexpr std::array<std::uint8_t, 256> kPop8 = makePop8();

} // namespace

void cellCounts(const Footprint& fp, int L, int dxp, int dyp, Mask mask,
                std::array<std::uint8_t, 64>& counts) {
    const int DX = L * dxp, DY = L * dyp, span = 2 * L - 1;
    // spans[t]: the footprint's row at offset DY - (L - 1) + t, every offset a source cell row
    // can have with an output cell row of this pixel pair.
    std::array<Span, 15> spans;
    fp.rows(DY - (L - 1), span, spans.data());
    // Output cell (ro, co) sees source cells DX + co - hi .. DX + co - lo of source row rs,
    // through the span at t = ro - rs + L - 1.
    auto seen = [&](const Span& sp, int co, int& a, int& b) {
        a = std::max(0, DX + co - sp.hi);
        b = std::min(L - 1, DX + co - sp.lo);
        return !sp.empty() && a <= b;
    };
    const int side = 8 / L;
    if (mask == kMaskFull) {
        // Every source cell holds side^2 subpixels: a sliding sum over t of the lengths seen.
        std::array<std::array<int, 8>, 16> sum{};
        for (int t = 0; t < span; ++t)
            for (int co = 0; co < L; ++co) {
                int a, b;
                const int len = seen(spans[std::size_t(t)], co, a, b) ? b - a + 1 : 0;
                sum[std::size_t(t) + 1][std::size_t(co)] =
                    sum[std::size_t(t)][std::size_t(co)] + len;
            }
        for (int ro = 0; ro < L; ++ro)
            for (int co = 0; co < L; ++co)
                counts[std::size_t(ro * L + co)] =
                    std::uint8_t(side * side *
                                 (sum[std::size_t(ro + L)][std::size_t(co)] -
                                  sum[std::size_t(ro)][std::size_t(co)]));
        return;
    }
    // prefix[rs][cs]: covered subpixels of the source cells left of cs in cell row rs.
    std::array<std::array<int, 9>, 8> prefix{};
    for (int rs = 0; rs < L; ++rs)
        for (int cs = 0; cs < L; ++cs) {
            int n = 0;
            for (int ry = rs * side; ry < rs * side + side; ++ry)
                n += kPop8[(std::uint8_t(mask >> ((7 - ry) * 8)) >> (cs * side)) &
                           ((1u << side) - 1u)];
            prefix[std::size_t(rs)][std::size_t(cs) + 1] =
                prefix[std::size_t(rs)][std::size_t(cs)] + n;
        }
    for (int ro = 0; ro < L; ++ro)
        for (int co = 0; co < L; ++co) {
            int n = 0;
            for (int rs = 0; rs < L; ++rs) {
                int a, b;
                if (seen(spans[std::size_t(ro - rs + L - 1)], co, a, b))
                    n += prefix[std::size_t(rs)][std::size_t(b) + 1] -
                         prefix[std::size_t(rs)][std::size_t(a)];
            }
            counts[std::size_t(ro * L + co)] = std::uint8_t(n);
        }
}

void cellCovers(const Footprint& fp, int L, int dxp, int dyp, Mask* covers) {
    const int DX = L * dxp, DY = L * dyp, span = 2 * L - 1, side = 8 / L;
    std::array<Span, 15> spans;
    fp.rows(DY - (L - 1), span, spans.data());
    // rowBits[rs]: the subpixels of source cell row rs (its side rows of bits).
    std::array<Mask, 8> rowBits{};
    for (int rs = 0; rs < L; ++rs)
        for (int ry = rs * side; ry < rs * side + side; ++ry)
            rowBits[std::size_t(rs)] |= Mask(0xffu) << ((7 - ry) * 8);
    for (int ro = 0; ro < L; ++ro)
        for (int co = 0; co < L; ++co) {
            Mask m = 0;
            for (int rs = 0; rs < L; ++rs) {
                const Span& sp = spans[std::size_t(ro - rs + L - 1)];
                // Source cells DX + co - hi .. DX + co - lo of the row (as in cellCounts).
                const int a = std::max(0, DX + co - sp.hi), b = std::min(L - 1, DX + co - sp.lo);
                if (sp.empty() || a > b) continue;
                // Subpixel columns a side .. (b + 1) side - 1 in every byte of the row.
                const std::uint64_t cols = ((std::uint64_t(1) << ((b + 1) * side)) - 1u) &
                                           ~((std::uint64_t(1) << (a * side)) - 1u);
                m |= rowBits[std::size_t(rs)] & (cols * 0x0101010101010101ULL);
            }
            covers[ro * L + co] = m;
        }
}

namespace {

void coveredCountsPortable(Mask mask, const Mask* covers, int cells, int* counts) {
    for (int k = 0; k < cells; ++k) counts[k] = bitCount(mask & covers[k]);
}

#if (defined(__x86_64__) || defined(__i386__)) && !defined(__POPCNT__) && defined(__GNUC__)
__attribute__((target("popcnt"))) void coveredCountsPopcnt(Mask mask, const Mask* covers, int cells,
                                                           int* counts) {
    for (int k = 0; k < cells; ++k) counts[k] = __builtin_popcountll(mask & covers[k]);
}
// (Initialised before main: __builtin_cpu_init first, as GCC asks of constructors.)
const bool kHasPopcnt = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("popcnt") != 0;
}();
#else
void coveredCountsPopcnt(Mask mask, const Mask* covers, int cells, int* counts) {
    coveredCountsPortable(mask, covers, cells, counts);
}
const bool kHasPopcnt = true;
#endif

} // namespace

void coveredCounts(Mask mask, const Mask* covers, int cells, int* counts) {
    if (kHasPopcnt)
        coveredCountsPopcnt(mask, covers, cells, counts);
    else
        coveredCountsPortable(mask, covers, cells, counts);
}

CellMemo::CellMemo(const ApertureShape& shape, const std::array<int, 4>& maxScale, int reach)
    : shape_(&shape), maxScale_(maxScale), reach_(reach), side_(2 * reach + 1) {
    for (std::size_t i = 0; i < 4; ++i) {
        slots_[i].resize(std::size_t(2 * maxScale_[i] + 1));
        covers_[i].resize(std::size_t(2 * maxScale_[i] + 1));
    }
}

const Mask* CellMemo::covers(int L, double scale, int dxp, int dyp) {
    const std::size_t i = std::size_t(index(L)), cells = std::size_t(L) * std::size_t(L);
    std::vector<Mask>& row = covers_[i][std::size_t(int(scale) + maxScale_[i])];
    if (row.empty()) {
        const std::size_t n = std::size_t(side_) * std::size_t(side_) * cells;
        if (coverBytes_ + n * sizeof(Mask) > kCoverBytes) return nullptr;
        coverBytes_ += n * sizeof(Mask);
        row.resize(n);
    }
    const std::size_t at = std::size_t((dyp + reach_) * side_ + (dxp + reach_));
    Mask* m = &row[at * cells];
    Slot& s = slot(L, scale, dxp, dyp);
    if (!(s.state & 4u)) {
        cellCovers(Footprint(*shape_, scale), L, dxp, dyp, m);
        s.state |= 4u;
    }
    return m;
}

void CellMemo::fillCover(Slot& s, int L, double scale, int dxp, int dyp) const {
    const Footprint fp(*shape_, scale);
    s.cover = std::uint8_t(
        fp.classify(L * dxp - (L - 1), L * dxp + (L - 1), L * dyp - (L - 1), L * dyp + (L - 1)));
    s.state |= 1u;
}

void CellMemo::fillCounts(Slot& s, int L, double scale, int dxp, int dyp) const {
    cellCounts(Footprint(*shape_, scale), L, dxp, dyp, kMaskFull, s.counts);
    s.state |= 2u;
}

} // namespace deep::detail
