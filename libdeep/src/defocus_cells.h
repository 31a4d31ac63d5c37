// The cells of an output pixel that a footprint of defocus() covers from a source pixel, and a
// per-thread memo of them (the thick volume pieces of every slice ask for the same few scales and
// offsets again and again; for partial masks it holds which source subpixels reach each cell, so
// a piece's counts are one AND and bit count a cell). Internal to the library.
#pragma once

#include "defocus_footprint.h"

#include <deep/mask.h>

#include <array>
#include <cstdint>
#include <vector>

namespace deep::detail {

/// counts[cell] for the pixel pair at pixel offset (dxp, dyp): the covered subpixels of the
/// source pixel (`mask`) whose footprint `fp` on lattice L holds the output cell (cells from the
/// top row, left to right).
void cellCounts(const Footprint& fp, int L, int dxp, int dyp, Mask mask,
                std::array<std::uint8_t, 64>& counts);

/// covers[cell] (L * L of them) for the same pixel pair: the source subpixels whose footprint
/// holds the output cell, so that cellCounts of any mask m is bitCount(m & covers[cell]).
void cellCovers(const Footprint& fp, int L, int dxp, int dyp, Mask* covers);

/// counts[k] = bitCount(mask & covers[k]) for k < cells (the popcount instruction where the CPU
/// has it, even in the portable build).
void coveredCounts(Mask mask, const Mask* covers, int cells, int* counts);

/// For lattice L, integer signed scale s and pixel offsets |dxp|, |dyp| <= reach: how the
/// footprint of scale s covers the cell offsets between the two pixels (Footprint::classify) and
/// its cellCounts for a full mask, each computed once. Scales beyond maxScale(L) and offsets
/// beyond reach are not held (held() is false): the caller computes them itself.
class CellMemo {
public:
    CellMemo() = default;
    /// `maxScale[i]`: the largest |scale| asked for on lattice 1 << i (i = 0..3).
    CellMemo(const ApertureShape& shape, const std::array<int, 4>& maxScale, int reach);
    bool held(int L, double scale, int dxp, int dyp) const {
        const int i = index(L);
        return i >= 0 && scale >= -maxScale_[std::size_t(i)] &&
               scale <= maxScale_[std::size_t(i)] && dxp >= -reach_ && dxp <= reach_ &&
               dyp >= -reach_ && dyp <= reach_ && scale == double(int(scale));
    }
    Footprint::Cover cover(int L, double scale, int dxp, int dyp) {
        Slot& s = slot(L, scale, dxp, dyp);
        if (!(s.state & 1u)) fillCover(s, L, scale, dxp, dyp);
        return Footprint::Cover(s.cover);
    }
    const std::array<std::uint8_t, 64>& counts(int L, double scale, int dxp, int dyp) {
        Slot& s = slot(L, scale, dxp, dyp);
        if (!(s.state & 2u)) fillCounts(s, L, scale, dxp, dyp);
        return s.counts;
    }
    /// cellCovers (L * L masks) of a held pixel pair, or null when the memo's budget for them
    /// (kCoverBytes a memo) is spent: the caller then computes them itself.
    const Mask* covers(int L, double scale, int dxp, int dyp);
    static constexpr std::size_t kCoverBytes = std::size_t(64) << 20;

private:
    struct Slot {
        std::uint8_t state = 0; // bit 0: cover known, bit 1: counts known, bit 2: covers known
        std::uint8_t cover = 0;
        std::array<std::uint8_t, 64> counts{};
    };
    static int index(int L) { return L == 1 ? 0 : L == 2 ? 1 : L == 4 ? 2 : L == 8 ? 3 : -1; }
    Slot& slot(int L, double scale, int dxp, int dyp) {
        const std::size_t i = std::size_t(index(L));
        std::vector<Slot>& row = slots_[i][std::size_t(int(scale) + maxScale_[i])];
        if (row.empty()) row.resize(std::size_t(side_) * std::size_t(side_));
        return row[std::size_t((dyp + reach_) * side_ + (dxp + reach_))];
    }
    void fillCover(Slot& s, int L, double scale, int dxp, int dyp) const;
    void fillCounts(Slot& s, int L, double scale, int dxp, int dyp) const;

    const ApertureShape* shape_ = nullptr;
    std::array<int, 4> maxScale_{};
    int reach_ = -1, side_ = 0;
    // Per lattice, per scale + maxScale: (2 reach + 1)^2 slots, allocated on first use; the
    // same for the covers, L * L masks a slot.
    std::array<std::vector<std::vector<Slot>>, 4> slots_;
    std::array<std::vector<std::vector<Mask>>, 4> covers_;
    std::size_t coverBytes_ = 0;
};

} // namespace deep::detail
