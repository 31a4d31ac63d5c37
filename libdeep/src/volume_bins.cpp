#include "volume_bins.h"

#include "deep/radix_sort.h"
#include "log_transmittance.h"
#include "optical_quantiles.h"

#include <deep/mask.h>
#include <deep/sample_split.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace deep::detail {
namespace {

// Below this many candidates a pixel is left to the clustering and the queue alone.
constexpr std::size_t kMinCandidates = 64;
// Depth bins a pixel: K / 4, so that each bin may keep about 4 groups of differing alpha (measured
// on the fog frame: K / 4 bins give 0.4x the flattened error of K bins merged down to K).
constexpr int kBinsPerLimit = 4;
// Sub-bins a bin where pieces overlap in a subpixel (each composited as coincident volumes).
constexpr int kFineBins = 8;
// Subpixel cuts (surfaces inside the fog, one a subpixel they cover) allowed a candidate volume.
constexpr std::size_t kCutsPerCandidate = 4;
// At most this many groups of a pixel are merged by a scan of their pairs' costs, not a heap.
constexpr std::size_t kScanGroups = 64;
// Optical depth that stands for an opaque piece.
constexpr double kOpaqueDepth = 50.0;

int compareFloats(const float* a, const float* b, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t x = detail::orderedBits(a[k]), y = detail::orderedBits(b[k]);
        if (x != y) return x < y ? -1 : 1;
    }
    return 0;
}

// The part of a log sample with log1p(-alpha) = logT between fractions of its depth range dx
// apart: as splitFraction (sample_split.h) with the logarithm computed once a hit.
SplitAlpha logPart(double alpha, double logT, double dx) {
    if (alpha >= 1.0) return {1.0, 1.0};
    if (alpha < double(FLT_MIN)) return {alpha * dx, dx};
    const double part = -std::expm1(dx * logT);
    return {part, part / alpha};
}

// Whether hit i may be binned (valid, thick, log, no flag but matte, no normal when normals are
// a key).
inline bool isCandidate(const PixelHits& hits, std::size_t i, const CollapseOptions& options) {
    const Flags f = hits.flags[i];
    if ((f & ~kFlagMatte) != 0 || !(hits.zb[i] > hits.zf[i])) return false;
    if (options.normalTolerance) {
        const float* n = &hits.normal[3 * i];
        if (n[0] != 0.0f || n[1] != 0.0f || n[2] != 0.0f) return false;
    }
    return true;
}

} // namespace

bool VolumeBinner::makeRuns(const PixelHits& hits, const std::vector<std::uint8_t>& valid) {
    runs_.clear();
    auto byFirst = [](const auto& x, const auto& y) { return x.first < y.first; };
    // Candidates by front (one flags and id: their order) merge into runs as they come; in any
    // other order they are sorted first.
    frontOrder_ = true;
    // The open run in locals (no chain of stores and loads through runs_).
    double last = -HUGE_VAL, lo = 0.0, hi = -HUGE_VAL;
    for (std::uint32_t i : cand_) {
        const double zf = hits.zf[i], zb = hits.zb[i];
        if (zf < last) {
            frontOrder_ = false;
            break;
        }
        last = zf;
        if (zf <= hi) {
            hi = std::max(hi, zb);
        } else {
            if (hi > -HUGE_VAL) runs_.emplace_back(lo, hi);
            lo = zf;
            hi = zb;
        }
    }
    if (frontOrder_ && hi > -HUGE_VAL) runs_.emplace_back(lo, hi);
    if (!frontOrder_) {
        runs_.clear();
        for (std::uint32_t i : cand_) runs_.emplace_back(hits.zf[i], hits.zb[i]);
        std::sort(runs_.begin(), runs_.end(), byFirst);
        std::size_t r = 0;
        for (std::size_t k = 1; k < runs_.size(); ++k) {
            if (runs_[k].first <= runs_[r].second)
                runs_[r].second = std::max(runs_[r].second, runs_[k].second);
            else
                runs_[++r] = runs_[k];
        }
        runs_.resize(r + 1);
    }
    for (std::size_t i = 0; i < hits.size() && others_; ++i) {
        if (!valid[i] || binned_[i]) continue;
        for (const double z : {double(hits.zf[i]), double(hits.zb[i])}) {
            auto it = std::upper_bound(runs_.begin(), runs_.end(), std::make_pair(z, 0.0), byFirst);
            if (it != runs_.begin() && z < std::prev(it)->second && z > std::prev(it)->first)
                return true;
        }
    }
    return false;
}

void VolumeBinner::boundaries(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                              int bins, bool perSubpixel, WorkMeter& meter) {
    auto byFirst = [](const auto& x, const auto& y) { return x.first < y.first; };
    bound_.clear();
    for (const auto& run : runs_) {
        bound_.push_back(run.first);
        bound_.push_back(run.second);
    }
    // Every other hit's depths inside a run (with perSubpixel, they cut only their own subpixels,
    // below).
    for (std::size_t i = 0; i < hits.size() && !perSubpixel && others_; ++i) {
        if (!valid[i] || binned_[i]) continue;
        for (const double z : {double(hits.zf[i]), double(hits.zb[i])}) {
            auto it = std::upper_bound(runs_.begin(), runs_.end(), std::make_pair(z, 0.0), byFirst);
            if (it != runs_.begin() && z < std::prev(it)->second && z > std::prev(it)->first)
                bound_.push_back(z);
        }
    }
    // Quantiles of the optical depth (box-filtered over the subpixels, uniform in each hit).
    const int na = int(logT_.size() / cand_.size());
    const std::size_t n = cand_.size();
    density_.resize(n);
    double total = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t i = cand_[k];
        double tau = na ? 0.0 : 1.0;
        for (int a = 0; a < na; ++a) tau = std::max(tau, -logT_[k * std::size_t(na) + a]);
        tau = std::min(tau, 16.0) * bits_[k] / 64.0;
        density_[k] = tau / (double(hits.zb[i]) - double(hits.zf[i]));
        total += tau;
    }
    meter.add(2 * n + hits.size());
    quantiles_.compute(hits.zf.data(), hits.zb.data(), cand_.data(), n, density_.data(), total,
                       bins, bound_);
    std::sort(bound_.begin(), bound_.end());
    bound_.erase(std::unique(bound_.begin(), bound_.end()), bound_.end());
    cuts_.clear();
    if (perSubpixel) subpixelCuts(hits, valid, meter);
}

void VolumeBinner::subpixelCuts(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                                WorkMeter& meter) {
    const std::size_t nb = bound_.size() - 1;
    for (std::uint32_t i = 0; i < hits.size() && others_; ++i) {
        if (!valid[i] || binned_[i]) continue;
        for (int end = 0; end < 2; ++end) {
            const double z = end ? hits.zb[i] : hits.zf[i];
            if (end && !(z > double(hits.zf[i]))) break;
            const auto it = std::upper_bound(bound_.begin(), bound_.end(), z);
            if (it == bound_.begin() || it == bound_.end() || !(*std::prev(it) < z)) continue;
            const std::uint32_t j = std::uint32_t(it - bound_.begin() - 1);
            for (Mask m = effectiveMask(hits.mask[i]); m; m &= m - 1)
                cuts_.push_back(
                    {j * std::uint32_t(kSubpixelCount) + std::uint32_t(__builtin_ctzll(m)), z,
                     hits.flags[i], hits.id[i]});
        }
    }
    if (cuts_.empty()) return;
    // By cell and depth; of cuts at one depth in a cell the least (flags, id) stays.
    std::sort(cuts_.begin(), cuts_.end(), [](const Cut& x, const Cut& y) {
        if (x.cell != y.cell) return x.cell < y.cell;
        if (x.z != y.z) return x.z < y.z;
        if (x.flags != y.flags) return x.flags < y.flags;
        return x.id < y.id;
    });
    cuts_.erase(
        std::unique(cuts_.begin(), cuts_.end(),
                    [](const Cut& x, const Cut& y) { return x.cell == y.cell && x.z == y.z; }),
        cuts_.end());
    meter.add(cuts_.size());
    cellCut_.assign(nb * kSubpixelCount + 1, 0);
    for (const Cut& c : cuts_) ++cellCut_[c.cell + 1];
    for (std::size_t c = 1; c < cellCut_.size(); ++c) cellCut_[c] += cellCut_[c - 1];
}

void VolumeBinner::Piece::resize(std::size_t na, std::size_t nv) {
    part.resize(na + nv);
    factor.resize(na);
    tau.resize(na);
}

void VolumeBinner::cutPiece(std::size_t k, double dx, const HitLayout& layout, const float* alpha,
                            const float* value, Piece& p) const {
    const int na = layout.alphaCount, nv = layout.valueCount();
    for (int a = 0; a < na; ++a) {
        const SplitAlpha s = logPart(std::clamp(double(alpha[a]), 0.0, 1.0),
                                     logT_[k * std::size_t(na) + std::size_t(a)], dx);
        p.part[std::size_t(a)] = s.alpha;
        p.factor[std::size_t(a)] = s.colorFactor;
    }
    for (int c = 0; c < nv; ++c) {
        const int g = layout.valueAlpha[std::size_t(c)];
        p.part[std::size_t(na + c)] = value[c] * (g >= 0 ? p.factor[std::size_t(g)] : dx);
    }
    // Optical depth per alpha.
    for (int a = 0; a < na; ++a)
        p.tau[std::size_t(a)] = p.part[std::size_t(a)] >= 1.0
                                    ? kOpaqueDepth
                                    : -dx * logT_[k * std::size_t(na) + std::size_t(a)];
}

template <int NA, int NV>
[[gnu::always_inline]] inline void
VolumeBinner::binPiece(std::size_t k, double dx, bool first, bool last, const HitLayout& layout,
                       const float* alpha, const float* value, double* frontPart, double* inverse,
                       Piece& p) {
    const int na = NA >= 0 ? NA : layout.alphaCount, nv = NV >= 0 ? NV : layout.valueCount();
    for (int a = 0; a < na; ++a) {
        const std::size_t ka = k * std::size_t(na) + std::size_t(a);
        const double al = std::clamp(double(alpha[a]), 0.0, 1.0);
        double part, factor;
        if (first && last) { // the whole candidate
            part = al;
            factor = 1.0;
        } else if (al >= 1.0) {
            part = factor = 1.0;
        } else if (al < double(FLT_MIN)) {
            part = al * dx;
            factor = dx;
        } else {
            if (first) {
                frontPart[a] = 0.0;
                inverse[a] = 1.0 / al;
            }
            // The last piece from what its front pieces left: (1 - al) = (1 - front)(1 - part).
            const double front = frontPart[a];
            part = last ? std::clamp((al - front) / (1.0 - front), 0.0, al)
                        : -std::expm1(dx * logT_[ka]);
            factor = part * inverse[a];
            frontPart[a] = front + (1.0 - front) * part;
        }
        p.part[std::size_t(a)] = part;
        p.factor[std::size_t(a)] = factor;
        // The optical depths only serve the hazards of overlapping pieces (coincident_).
        if (coincident_) p.tau[std::size_t(a)] = part >= 1.0 ? kOpaqueDepth : -dx * logT_[ka];
    }
    const int* valueAlpha = layout.valueAlpha.data();
    double* values = p.part.data() + na;
    if constexpr (NA == 1) { // one alpha: its factor kept in a register
        const double f = p.factor[0];
        if (weighted_)
            for (int c = 0; c < nv; ++c) values[c] = value[c] * f;
        else
            for (int c = 0; c < nv; ++c) values[c] = value[c] * (valueAlpha[c] >= 0 ? f : dx);
    } else {
        const double* factor = p.factor.data();
        for (int c = 0; c < nv; ++c) {
            const int g = valueAlpha[c];
            values[c] = value[c] * (g >= 0 ? factor[g] : dx);
        }
    }
}

void VolumeBinner::addHazards(const HitLayout& layout, const double* part, const double* tau,
                              double* hazard, double* additive, bool first) {
    const int na = layout.alphaCount, nv = layout.valueCount();
    for (int c = 0; c < nv; ++c) {
        const int g = layout.valueAlpha[std::size_t(c)];
        const bool weighted = g >= 0 && part[g] > 0.0;
        const double h = weighted ? tau[g] * part[na + c] / part[g] : 0.0,
                     d = weighted ? 0.0 : part[na + c];
        hazard[c] = first ? h : hazard[c] + h;
        additive[c] = first ? d : additive[c] + d;
    }
}

template <int NA, int NV>
[[gnu::always_inline]] inline void
VolumeBinner::addPiece(const HitLayout& layout, std::size_t j, int s, std::size_t slot,
                       std::uint32_t k, bool legacy, double u, double v, const Piece& p) {
    const int na = NA >= 0 ? NA : layout.alphaCount, nv = NV >= 0 ? NV : layout.valueCount();
    double* e = &acc_[slot * stride_];
    double* et = e + 2 + na + nv;
    double* eh = et + na;
    double* ed = eh + nv;
    const double* part = p.part.data();
    const Mask bit = Mask(1) << s;
    if (!(covered_[j] & bit)) {
        covered_[j] |= bit;
        legacy_[j] = legacy ? (legacy_[j] | bit) : (legacy_[j] & ~bit);
    } else if (!legacy) {
        legacy_[j] &= ~bit;
    }
    if (!slotCovered_[slot]) {
        slotCovered_[slot] = 1;
        first_[slot] = k;
        e[0] = u;
        e[1] = v;
        for (int c = 0; c < na + nv; ++c) e[2 + c] = part[c];
        if (coincident_)
            for (int a = 0; a < na; ++a) et[a] = p.tau[std::size_t(a)];
        ed[nv] = 0.0;
        return;
    }
    // The hazards are needed only where pieces overlap, so only once a slot has a second piece:
    // then the first's from what it stored; and only when overlaps are composited (coincident_).
    if (coincident_) {
        if (slotCovered_[slot] == 1) {
            slotCovered_[slot] = 2;
            addHazards(layout, e + 2, et, eh, ed, true);
        }
        addHazards(layout, part, p.tau.data(), eh, ed, false);
    }
    if (u < e[1]) ed[nv] = 1.0; // overlaps a piece before it here
    e[0] = std::min(e[0], u);
    e[1] = std::max(e[1], v);
    double* ea = e + 2;
    double* ev = e + 2 + na;
    const int* valueAlpha = layout.valueAlpha.data();
    if constexpr (NA == 1) { // one alpha: its transmittance kept in a register
        const double t = 1.0 - ea[0];
        for (int c = 0; c < nv; ++c) ev[c] += (valueAlpha[c] >= 0 ? t : 1.0) * part[na + c];
    } else {
        for (int c = 0; c < nv; ++c) {
            const int g = valueAlpha[c];
            ev[c] += (g >= 0 ? 1.0 - ea[g] : 1.0) * part[na + c];
        }
    }
    for (int a = 0; a < na; ++a) {
        ea[a] += (1.0 - ea[a]) * part[a];
        if (coincident_) et[a] += p.tau[std::size_t(a)];
    }
}

template <int NA, int NV>
bool VolumeBinner::accumulateAs(const PixelHits& hits, const HitLayout& layout, std::size_t begin,
                                std::size_t end, bool coincident, WorkMeter& meter) {
    coincident_ = coincident;
    weighted_ = std::all_of(layout.valueAlpha.begin(), layout.valueAlpha.end(),
                            [](int g) { return g >= 0; });
    bool overlapped = false;
    const int na = NA >= 0 ? NA : layout.alphaCount, nv = NV >= 0 ? NV : layout.valueCount();
    const std::size_t nb = bound_.size() - 1;
    std::fill(covered_.begin(), covered_.begin() + std::ptrdiff_t(nb), Mask(0));
    std::fill(slotCovered_.begin(), slotCovered_.begin() + std::ptrdiff_t(slots()), 0);
    whole_.resize(std::size_t(na), std::size_t(nv));
    frontPart_.resize(std::size_t(na));
    inverse_.resize(std::size_t(na));
    // With the alphas' count known, binPiece's state lives in locals (registers: no store of a
    // composite may alias them).
    double frontLocal[NA > 0 ? NA : 1] = {}, inverseLocal[NA > 0 ? NA : 1] = {};
    double* frontPart = NA > 0 ? frontLocal : frontPart_.data();
    double* inverse = NA > 0 ? inverseLocal : inverse_.data();
    sub_.resize(std::size_t(na), std::size_t(nv));
    const double* bound = bound_.data();
    const bool anyCut = !cuts_.empty();
    // Within one (flags, id) the candidates come by front, so each one's first bin is found by
    // walking on from the one before (the bin upper_bound would give).
    std::size_t j0 = 0;
    for (std::size_t k = begin; k < end; ++k) {
        // The candidate's steps, counted once it is cut (the meter's test once a candidate).
        std::uint64_t steps = 0;
        const std::uint32_t i = cand_[k];
        const double zf = hits.zf[i], zb = hits.zb[i], len = zb - zf;
        const Mask mask = effectiveMask(hits.mask[i]);
        const bool legacy = hits.mask[i] == kMaskEmpty;
        const int bits = bits_[k];
        const float* alpha = &hits.alpha[i * std::size_t(na)];
        const float* value = hits.value.data() + i * std::size_t(nv);
        if (k == begin || zf < bound[j0])
            j0 = std::size_t(std::upper_bound(bound, bound + nb + 1, zf) - bound) - 1;
        while (j0 < nb && bound[j0 + 1] <= zf) ++j0;
        for (std::size_t j = j0; j < nb && bound[j] < zb; ++j) {
            const double u = std::max(zf, bound[j]), v = std::min(zb, bound[j + 1]);
            if (!(v > u)) continue;
            binPiece<NA, NV>(k, (v - u) / len, u == zf, v == zb, layout, alpha, value, frontPart,
                             inverse, whole_);
            steps += std::uint64_t(bits);
            for (Mask m = mask; m; m &= m - 1) {
                const int s = __builtin_ctzll(m);
                const std::size_t cell = j * kSubpixelCount + std::size_t(s);
                if (!anyCut) {
                    addPiece<NA, NV>(layout, j, s, cell, std::uint32_t(k), legacy, u, v, whole_);
                    continue;
                }
                const std::size_t slot = slotOf(cell);
                const std::uint32_t c0 = cellCut_[cell], c1 = cellCut_[cell + 1];
                if (c0 == c1) {
                    addPiece<NA, NV>(layout, j, s, slot, std::uint32_t(k), legacy, u, v, whole_);
                    continue;
                }
                // A hit of this subpixel inside the bin: the piece is cut at its depths, each
                // part kept in its segment (segment n lies behind the subpixel's n-th cut).
                std::uint32_t seg = 0;
                while (c0 + seg < c1 && cuts_[c0 + seg].z <= u) ++seg;
                double a = u;
                while (a < v) {
                    const double b = c0 + seg < c1 ? std::min(v, cuts_[c0 + seg].z) : v;
                    if (b > a) {
                        cutPiece(k, (b - a) / len, layout, alpha, value, sub_);
                        addPiece<NA, NV>(layout, j, s, slot + seg, std::uint32_t(k), legacy, a, b,
                                         sub_);
                        ++steps;
                    }
                    a = b;
                    ++seg;
                }
            }
        }
        meter.add(steps);
    }
    // Where pieces overlapped, their colour is the coincident volumes' (hazards add, colour
    // shared by optical depth), not front over back; without `coincident` the caller starts again
    // (on sub-bins, or with every subpixel cut alike) and only needs to know.
    const std::size_t ns = slots();
    for (std::size_t slot = 0; slot < ns; ++slot) {
        if (!slotCovered_[slot]) continue;
        double* e = &acc_[slot * stride_];
        const double* et = e + 2 + na + nv;
        const double* eh = et + na;
        const double* ed = eh + nv;
        if (ed[nv] == 0.0) continue;
        overlapped = true;
        if (!coincident) return true;
        for (int c = 0; c < nv; ++c) {
            const int g = layout.valueAlpha[std::size_t(c)];
            e[2 + na + c] = ed[c] + (g >= 0 && et[g] > 0.0 ? e[2 + g] * eh[c] / et[g] : 0.0);
        }
    }
    return overlapped;
}

bool VolumeBinner::accumulate(const PixelHits& hits, const HitLayout& layout, std::size_t begin,
                              std::size_t end, bool coincident, WorkMeter& meter) {
    // RGBA, the common layout, with its loops unrolled; any other the same code.
    if (layout.alphaCount == 1 && layout.valueCount() == 3)
        return accumulateAs<1, 3>(hits, layout, begin, end, coincident, meter);
    return accumulateAs<-1, -1>(hits, layout, begin, end, coincident, meter);
}

void VolumeBinner::refine(WorkMeter& meter) {
    coarse_ = bound_;
    bound_.clear();
    for (std::size_t j = 0; j + 1 < coarse_.size(); ++j)
        for (int f = 0; f < kFineBins; ++f)
            bound_.push_back(coarse_[j] + (coarse_[j + 1] - coarse_[j]) * f / kFineBins);
    bound_.push_back(coarse_.back());
    meter.add(bound_.size());
}

void VolumeBinner::fold(const HitLayout& layout) {
    const int na = layout.alphaCount, nv = layout.valueCount();
    const std::size_t nb = coarse_.size() - 1;
    if (foldAcc_.size() < acc_.size()) foldAcc_.resize(acc_.size());
    foldCovered_.assign(nb, 0);
    foldLegacy_.assign(nb, 0);
    if (foldFirst_.size() < first_.size()) foldFirst_.resize(first_.size());
    for (std::size_t j = 0; j < nb; ++j)
        for (int f = 0; f < kFineBins; ++f) {
            const std::size_t fine = j * std::size_t(kFineBins) + std::size_t(f);
            for (Mask m = covered_[fine]; m; m &= m - 1) {
                const int s = __builtin_ctzll(m);
                const Mask bit = Mask(1) << s;
                const double* b = &acc_[(fine * kSubpixelCount + std::size_t(s)) * stride_];
                double* e = &foldAcc_[(j * kSubpixelCount + std::size_t(s)) * stride_];
                const std::uint32_t first = first_[fine * kSubpixelCount + std::size_t(s)];
                if (!(foldCovered_[j] & bit)) {
                    foldCovered_[j] |= bit;
                    foldLegacy_[j] |= legacy_[fine] & bit;
                    foldFirst_[j * kSubpixelCount + std::size_t(s)] = first;
                    std::copy(b, b + 2 + na + nv, e);
                    continue;
                }
                // Sub-bins are apart in depth: front over back.
                if (!(legacy_[fine] & bit)) foldLegacy_[j] &= ~bit;
                std::uint32_t& ef = foldFirst_[j * kSubpixelCount + std::size_t(s)];
                ef = std::min(ef, first);
                e[0] = std::min(e[0], b[0]);
                e[1] = std::max(e[1], b[1]);
                for (int c = 0; c < nv; ++c) {
                    const int g = layout.valueAlpha[std::size_t(c)];
                    e[2 + na + c] += (g >= 0 ? 1.0 - e[2 + g] : 1.0) * b[2 + na + c];
                }
                for (int a = 0; a < na; ++a) e[2 + a] += (1.0 - e[2 + a]) * b[2 + a];
            }
        }
    std::swap(acc_, foldAcc_);
    std::swap(first_, foldFirst_);
    std::swap(bound_, coarse_);
    std::copy(foldCovered_.begin(), foldCovered_.end(), covered_.begin());
    std::copy(foldLegacy_.begin(), foldLegacy_.end(), legacy_.begin());
}

void VolumeBinner::group(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
                         WorkMeter& meter) {
    const std::size_t nb = bound_.size() - 1;
    std::uint32_t cls = 0;
    for (std::size_t j = 0; j < nb; ++j) {
        if (!covered_[j]) continue;
        // Subpixels no other hit cuts in this bin: one class, as one range.
        Mask cut = 0;
        if (!cuts_.empty())
            for (Mask m = covered_[j]; m; m &= m - 1) {
                const std::size_t cell = j * kSubpixelCount + std::size_t(__builtin_ctzll(m));
                if (cellCut_[cell + 1] > cellCut_[cell]) cut |= m & (~m + 1);
            }
        items_.clear();
        for (Mask m = covered_[j] & ~cut; m; m &= m - 1) {
            const int s = __builtin_ctzll(m);
            items_.emplace_back(s, slotOf(j * kSubpixelCount + std::size_t(s)));
        }
        if (!items_.empty())
            groupItems(layout, options, key, 0, std::uint32_t(j), -HUGE_VAL, HUGE_VAL, meter);
        if (cut) groupCut(layout, options, key, std::uint32_t(j), cut, cls, meter);
    }
}

void VolumeBinner::groupCut(const HitLayout& layout, const CollapseOptions& options,
                            std::uint32_t key, std::uint32_t j, Mask cut, std::uint32_t& cls,
                            WorkMeter& meter) {
    const auto cell = [&](int s) { return std::size_t(j) * kSubpixelCount + std::size_t(s); };
    // The bin's cut depths in layers within the depth tolerance (as the depth key would cluster
    // the hits that make them): [layerLo_[l], layerHi_[l]].
    cutZ_.clear();
    for (Mask m = cut; m; m &= m - 1) {
        const std::size_t c = cell(__builtin_ctzll(m));
        for (std::uint32_t k = cellCut_[c]; k < cellCut_[c + 1]; ++k) cutZ_.push_back(cuts_[k].z);
    }
    std::sort(cutZ_.begin(), cutZ_.end());
    const double tol = options.depthTolerance ? double(*options.depthTolerance) : 0.0;
    layerLo_.clear();
    layerHi_.clear();
    for (const double z : cutZ_) {
        if (layerLo_.empty() ||
            z - layerLo_.back() > (options.depthRelative ? tol * std::abs(layerLo_.back()) : tol)) {
            layerLo_.push_back(z);
            layerHi_.push_back(z);
        } else {
            layerHi_.back() = z;
        }
    }
    // Each cut subpixel's layers, one a cut in depth order; subpixels with the same sequence are
    // cut alike.
    cutOrder_.clear();
    std::fill(std::begin(layerAt_), std::end(layerAt_), 0u);
    layers_.clear();
    for (Mask m = cut; m; m &= m - 1) {
        const int s = __builtin_ctzll(m);
        const std::size_t c = cell(s);
        layerAt_[s] = std::uint32_t(layers_.size());
        for (std::uint32_t k = cellCut_[c]; k < cellCut_[c + 1]; ++k)
            layers_.push_back(
                std::uint32_t(std::upper_bound(layerLo_.begin(), layerLo_.end(), cuts_[k].z) -
                              layerLo_.begin() - 1));
        cutOrder_.push_back(s);
    }
    const auto layersOf = [&](int s) {
        const std::size_t c = cell(s);
        return std::make_pair(&layers_[layerAt_[s]], std::size_t(cellCut_[c + 1] - cellCut_[c]));
    };
    const auto alike = [&](int x, int y) {
        const auto [lx, nx] = layersOf(x);
        const auto [ly, ny] = layersOf(y);
        return nx == ny && std::equal(lx, lx + nx, ly);
    };
    std::sort(cutOrder_.begin(), cutOrder_.end(), [&](int x, int y) {
        const auto [lx, nx] = layersOf(x);
        const auto [ly, ny] = layersOf(y);
        if (nx != ny) return nx < ny;
        for (std::size_t k = 0; k < nx; ++k)
            if (lx[k] != ly[k]) return lx[k] < ly[k];
        return x < y;
    });
    meter.add(cutZ_.size() + cutOrder_.size() * 8);
    std::size_t p = 0;
    while (p < cutOrder_.size()) {
        std::size_t q = p + 1;
        while (q < cutOrder_.size() && alike(cutOrder_[p], cutOrder_[q])) ++q;
        const auto [layer, n] = layersOf(cutOrder_[p]);
        // Two cuts of a subpixel in one layer: each such subpixel is a class of its own, its
        // segments between its own cuts.
        const bool own = std::adjacent_find(layer, layer + n) != layer + n;
        for (std::size_t a = p; a < q; a = own ? a + 1 : q) {
            const std::size_t b = own ? a + 1 : q;
            const Cut* cuts = &cuts_[cellCut_[cell(cutOrder_[a])]];
            // Segment k: behind the layer of cut k - 1, in front of the layer of cut k.
            for (std::size_t seg = 0; seg <= n; ++seg) {
                items_.clear();
                for (std::size_t t = a; t < b; ++t) {
                    const int s = cutOrder_[t];
                    const std::size_t slot = slotOf(cell(s)) + seg;
                    if (slotCovered_[slot]) items_.emplace_back(s, slot);
                }
                if (items_.empty()) continue;
                std::sort(items_.begin(), items_.end());
                const double lo = seg == 0 ? bound_[j]
                                  : own    ? cuts[seg - 1].z
                                           : layerHi_[layer[seg - 1]];
                const double hi = seg == n ? bound_[j + 1]
                                  : own    ? cuts[seg].z
                                           : layerLo_[layer[seg]];
                groupItems(layout, options, key, ++cls, j, lo, hi, meter);
            }
        }
        p = q;
    }
}

template <int NOUT>
void VolumeBinner::groupItemsAs(const HitLayout& layout, const CollapseOptions& options,
                                std::uint32_t key, std::uint32_t cls, std::uint32_t j,
                                double rangeLo, double rangeHi, WorkMeter& meter) {
    const int na = layout.alphaCount, nv = layout.valueCount(), nout = NOUT >= 0 ? NOUT : na + nv;
    const bool byAlpha = options.alphaTolerance.has_value() && na > 0;
    const bool byColor = options.colorTolerance.has_value() && nv > 0;
    // The channels a tolerance checks, and each one's tolerance.
    checked_.clear();
    tolOf_.clear();
    for (int c = 0; c < nout; ++c)
        if (c < na ? byAlpha : byColor) {
            checked_.push_back(c);
            tolOf_.push_back(c < na ? *options.alphaTolerance : *options.colorTolerance);
        }
    const std::size_t nc = checked_.size();
    const int* ck = checked_.data();
    const double* tol = tolOf_.data();
    lo_.resize(nc);
    hi_.resize(nc);
    // Each item's composite (alphas, then values), looked up once.
    const std::size_t n = items_.size();
    entries_.resize(n);
    for (std::size_t t = 0; t < n; ++t) entries_[t] = &acc_[items_[t].second * stride_] + 2;
    const double* const* entry = entries_.data();
    order_.resize(n);
    for (std::size_t t = 0; t < n; ++t) order_[t] = int(t);
    // Sorted by the first alpha unless every checked channel fits the tolerance already.
    bool oneGroup = nc == 0;
    if (!oneGroup) {
        const double* e0 = entry[0];
        for (std::size_t k = 0; k < nc; ++k) lo_[k] = hi_[k] = e0[ck[k]];
        // Stops at the first subpixel that spreads a checked channel beyond its tolerance.
        oneGroup = true;
        for (std::size_t t = 1; t < n && oneGroup; ++t) {
            const double* e = entry[t];
            for (std::size_t k = 0; k < nc; ++k) {
                lo_[k] = std::min(lo_[k], e[ck[k]]);
                hi_[k] = std::max(hi_[k], e[ck[k]]);
                oneGroup = oneGroup && hi_[k] - lo_[k] <= tol[k];
            }
        }
    }
    if (!oneGroup) {
        // In (first channel, subpixel) order, the order of sorting the pairs: counted into
        // buckets by value (a monotone map, so the buckets are in order), then a stable
        // insertion sort by value, which moves items only within their bucket.
        firstOf_.resize(n);
        bucketOf_.resize(n);
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        for (std::size_t t = 0; t < n; ++t) {
            const double x = entry[t][0];
            firstOf_[t] = x == 0.0 ? 0.0 : x; // -0 as 0, as == sees it
            lo = std::min(lo, firstOf_[t]);
            hi = std::max(hi, firstOf_[t]);
        }
        // Four buckets an item: the composites crowd a few of n buckets, and the insertion
        // sort's mispredicted moves cost more than counting into more (2% of the collapse).
        const std::size_t nk = 4 * n;
        double scale = std::isfinite(hi - lo) && hi > lo ? double(nk) / (hi - lo) : 0.0;
        if (!std::isfinite(scale)) scale = 0.0;
        bucketStart_.assign(nk + 1, 0);
        // (x - lo) * scale is in [0, nk]: the signed conversion is exact and cheaper.
        for (std::size_t t = 0; t < n; ++t) {
            const std::size_t b =
                scale > 0.0
                    ? std::min(nk - 1, std::size_t(std::int64_t((firstOf_[t] - lo) * scale)))
                    : 0;
            bucketOf_[t] = std::uint32_t(b);
            ++bucketStart_[b + 1];
        }
        for (std::size_t b = 1; b <= nk; ++b) bucketStart_[b] += bucketStart_[b - 1];
        for (std::size_t t = 0; t < n; ++t) order_[bucketStart_[bucketOf_[t]]++] = int(t);
        const double* first = firstOf_.data();
        int* order = order_.data();
        for (std::size_t a = 1; a < n; ++a) {
            const int t = order[a];
            const double x = first[t];
            std::size_t b = a;
            for (; b > 0 && first[order[b - 1]] > x; --b) order[b] = order[b - 1];
            order[b] = t;
        }
    }
    meter.add(n * std::size_t(nout + 1));
    std::size_t p = 0;
    while (p < n) {
        const double* e0 = entry[order_[p]];
        for (std::size_t k = 0; k < nc; ++k) lo_[k] = hi_[k] = e0[ck[k]];
        std::size_t q = p + 1;
        for (; q < n; ++q) {
            const double* e = entry[order_[q]];
            bool fits = true;
            for (std::size_t k = 0; k < nc && fits; ++k)
                fits = std::max(hi_[k], e[ck[k]]) - std::min(lo_[k], e[ck[k]]) <= tol[k];
            if (!fits) break;
            for (std::size_t k = 0; k < nc; ++k) {
                lo_[k] = std::min(lo_[k], e[ck[k]]);
                hi_[k] = std::max(hi_[k], e[ck[k]]);
            }
        }
        // Subpixels order_[p, q) become one group.
        Group g{key,      j,         std::uint32_t(q - p), ~0u, cls, 0, true,
                HUGE_VAL, -HUGE_VAL, groupSum_.size(),     true};
        groupSum_.resize(groupSum_.size() + std::size_t(nout), 0.0);
        double* sum = &groupSum_[g.sum];
        // The members' fields gathered in registers (sums too, where their count is known).
        Mask mask = 0;
        bool legacy = true;
        double zf = HUGE_VAL, zb = -HUGE_VAL;
        std::uint32_t firstHit = ~0u;
        const Mask legacyBits = legacy_[j];
        double local[NOUT > 0 ? NOUT : 1] = {};
        for (std::size_t t = p; t < q; ++t) {
            const auto [s, slot] = items_[std::size_t(order_[t])];
            const double* e = entry[order_[t]] - 2;
            mask |= Mask(1) << s;
            legacy = legacy && ((legacyBits >> s) & 1u);
            zf = std::min(zf, e[0]);
            zb = std::max(zb, e[1]);
            firstHit = std::min(firstHit, first_[slot]);
            if constexpr (NOUT > 0)
                for (int c = 0; c < NOUT; ++c) local[c] += e[2 + c];
            else
                for (int c = 0; c < nout; ++c) sum[c] += e[2 + c];
        }
        if constexpr (NOUT > 0)
            for (int c = 0; c < NOUT; ++c) sum[c] = local[c];
        g.mask = mask;
        g.legacy = legacy;
        g.zf = zf;
        g.zb = zb;
        g.first = firstHit;
        // Within the class's segment (pieces of a member that start or end beyond it moved in).
        g.zf = std::clamp(g.zf, rangeLo, rangeHi);
        g.zb = std::clamp(g.zb, rangeLo, rangeHi);
        if (!(g.zb > g.zf)) {
            g.zf = rangeLo;
            g.zb = rangeHi;
        }
        groups_.push_back(g);
        p = q;
    }
}

void VolumeBinner::groupItems(const HitLayout& layout, const CollapseOptions& options,
                              std::uint32_t key, std::uint32_t cls, std::uint32_t j, double rangeLo,
                              double rangeHi, WorkMeter& meter) {
    if (layout.alphaCount + layout.valueCount() == 4) // RGBA, its loops unrolled
        return groupItemsAs<4>(layout, options, key, cls, j, rangeLo, rangeHi, meter);
    groupItemsAs<-1>(layout, options, key, cls, j, rangeLo, rangeHi, meter);
}

// b joins a: its hits, coverage, depth range and sums become a's.
void VolumeBinner::join(Group& a, Group& b, int nout) {
    a.count += b.count;
    a.mask |= b.mask;
    a.legacy = a.legacy && b.legacy;
    a.zf = std::min(a.zf, b.zf);
    a.zb = std::max(a.zb, b.zb);
    a.first = std::min(a.first, b.first);
    for (int c = 0; c < nout; ++c)
        groupSum_[a.sum + std::size_t(c)] += groupSum_[b.sum + std::size_t(c)];
    b.alive = false;
}

void VolumeBinner::reduce(std::size_t limit, int nout, WorkMeter& meter) {
    std::size_t alive = groups_.size();
    if (alive <= limit || nout == 0) return;
    // The pixel's mean transmittance in front of each bin (bins in depth order; groups of all
    // keys count).
    const std::size_t nb = bound_.size() - 1;
    std::vector<double>& front = lo_;
    front.assign(nb + 1, 0.0);
    for (const Group& g : groups_) front[g.bin + 1] += groupSum_[g.sum] / kSubpixelCount;
    double t = 1.0;
    for (std::size_t j = 0; j <= nb; ++j) {
        const double a = std::clamp(front[j], 0.0, 1.0);
        t *= 1.0 - a;
        front[j] = t;
    }
    // Groups of one (key, bin, class) are consecutive and sorted by their first alpha: neighbours.
    auto mean = [&](const Group& g, int c) { return groupSum_[g.sum + std::size_t(c)] / g.count; };
    auto cost = [&](std::size_t x, std::size_t y) {
        const Group &a = groups_[x], &b = groups_[y];
        double d = 0.0;
        for (int c = 0; c < nout; ++c) d = std::max(d, std::abs(mean(a, c) - mean(b, c)));
        return d * double(a.count) * double(b.count) / double(a.count + b.count) * front[a.bin];
    };
    std::vector<MergePair>& heap = heap_;
    std::vector<std::uint32_t>& next = next_;
    std::vector<std::uint32_t>& prev = prev_;
    heap.clear();
    next.resize(groups_.size());
    prev.resize(groups_.size());
    const std::uint32_t none = ~0u;
    if (groups_.size() <= kScanGroups) {
        // Few groups: each merge takes the least (cost, first group) of the current neighbour
        // pairs by a scan of their costs, the pair the heap below would pop (its stale entries
        // skipped), without the heap.
        std::vector<double>& pairCost = pairCost_;
        pairCost.resize(groups_.size());
        for (std::size_t k = 0; k < groups_.size(); ++k) {
            const bool linked = k + 1 < groups_.size() && groups_[k + 1].key == groups_[k].key &&
                                groups_[k + 1].bin == groups_[k].bin &&
                                groups_[k + 1].cls == groups_[k].cls;
            next[k] = linked ? std::uint32_t(k + 1) : none;
            prev[k] = k > 0 && next[k - 1] == k ? std::uint32_t(k - 1) : none;
            if (linked) pairCost[k] = cost(k, k + 1);
        }
        while (alive > limit) {
            std::uint32_t x = none;
            for (std::uint32_t k = 0; k < groups_.size(); ++k)
                if (groups_[k].alive && next[k] != none && (x == none || pairCost[k] < pairCost[x]))
                    x = k;
            meter.add(groups_.size() + std::uint64_t(nout));
            if (x == none) break;
            const std::uint32_t y = next[x];
            join(groups_[x], groups_[y], nout);
            --alive;
            next[x] = next[y];
            if (next[y] != none) prev[next[y]] = x;
            if (next[x] != none) pairCost[x] = cost(x, next[x]);
            if (prev[x] != none) pairCost[prev[x]] = cost(prev[x], x);
        }
        return;
    }
    for (std::size_t k = 0; k < groups_.size(); ++k) {
        const bool linked = k + 1 < groups_.size() && groups_[k + 1].key == groups_[k].key &&
                            groups_[k + 1].bin == groups_[k].bin &&
                            groups_[k + 1].cls == groups_[k].cls;
        next[k] = linked ? std::uint32_t(k + 1) : none;
        prev[k] = k > 0 && next[k - 1] == k ? std::uint32_t(k - 1) : none;
        if (linked)
            heap.push_back({cost(k, k + 1), std::uint32_t(k), std::uint32_t(k + 1),
                            groups_[k].count, groups_[k + 1].count});
    }
    std::make_heap(heap.begin(), heap.end());
    while (alive > limit && !heap.empty()) {
        std::pop_heap(heap.begin(), heap.end());
        const MergePair p = heap.back();
        heap.pop_back();
        meter.add(std::uint64_t(nout) + 8);
        Group &a = groups_[p.x], &b = groups_[p.y];
        if (!a.alive || !b.alive || next[p.x] != p.y || a.count != p.cx || b.count != p.cy)
            continue;
        // b joins a; a keeps its place (its sums are no longer sorted, but neighbours stay).
        join(a, b, nout);
        --alive;
        next[p.x] = next[p.y];
        if (next[p.y] != none) prev[next[p.y]] = p.x;
        // The pairs on either side changed cost; their old entries are stale (counts differ).
        if (next[p.x] != none) {
            heap.push_back(
                {cost(p.x, next[p.x]), p.x, next[p.x], a.count, groups_[next[p.x]].count});
            std::push_heap(heap.begin(), heap.end());
        }
        if (prev[p.x] != none) {
            heap.push_back(
                {cost(prev[p.x], p.x), prev[p.x], p.x, groups_[prev[p.x]].count, a.count});
            std::push_heap(heap.begin(), heap.end());
        }
    }
}

void VolumeBinner::write(const PixelHits& hits, int na, int nv, PixelHits& out,
                         std::vector<std::uint32_t>& source) const {
    for (const Group& g : groups_) {
        if (!g.alive) continue;
        const std::uint32_t hit = cand_[g.first];
        out.mask.push_back(g.mask == kMaskFull && g.legacy ? kMaskEmpty : g.mask);
        out.zf.push_back(float(g.zf));
        out.zb.push_back(std::max(float(g.zb), float(g.zf)));
        out.flags.push_back(hits.flags[hit]);
        out.id.push_back(hits.id[hit]);
        out.normal.resize(out.normal.size() + 3); // zeros
        const double* sum = &groupSum_[g.sum];
        for (int c = 0; c < na; ++c)
            out.alpha.push_back(float(std::clamp(sum[c] / g.count, 0.0, 1.0)));
        for (int c = 0; c < nv; ++c) out.value.push_back(float(sum[na + c] / g.count));
        source.push_back(hit);
    }
}

std::size_t VolumeBinner::depthGroups(const PixelHits& hits, const CollapseOptions& options,
                                      int most) {
    if (!options.depthTolerance) return 1;
    const double t = *options.depthTolerance;
    const int na = int(logT_.size() / std::max<std::size_t>(cand_.size(), 1));
    // With an alpha key a group of one depth still splits where its alphas spread beyond the
    // tolerance: the fewest intervals of that width its first alphas fit in (a lower bound).
    const bool byAlpha = options.alphaTolerance.has_value() && na > 0;
    const double at = byAlpha ? double(*options.alphaTolerance) : 0.0;
    auto alphaGroups = [&](const auto& alphaAt, std::size_t a, std::size_t b, bool withAlpha) {
        if (!byAlpha || !withAlpha) return std::size_t(1);
        alphas_.clear();
        for (std::size_t k = a; k < b; ++k) alphas_.push_back(alphaAt(k));
        std::sort(alphas_.begin(), alphas_.end());
        std::size_t groups = 0;
        float start = 0.0f;
        for (std::size_t k = 0; k < alphas_.size(); ++k)
            if (k == 0 || double(alphas_[k]) - double(start) > at) {
                ++groups;
                start = alphas_[k];
            }
        return groups;
    };
    auto count = [&](const auto& depthAt, const auto& alphaAt, std::size_t n,
                     bool withAlpha = true) {
        std::size_t groups = 0, first = 0;
        double start = 0.0;
        for (std::size_t k = 0; k <= n && groups <= std::size_t(most); ++k)
            if (k == n || k == 0 ||
                depthAt(k) - start > (options.depthRelative ? t * std::abs(start) : t)) {
                if (k > 0) groups += alphaGroups(alphaAt, first, k, withAlpha);
                if (k < n) start = depthAt(k);
                first = k;
            }
        return groups;
    };
    const auto depthOf = [&](std::size_t k) { return double(depth_[k].first); };
    const auto alphaOf = [&](std::size_t k) { return depth_[k].second; };
    auto byDepth = [](const auto& x, const auto& y) { return x.first < y.first; };
    std::size_t fronts;
    if (frontOrder_) { // the candidates already by front: counted in place
        const auto frontAt = [&](std::size_t k) { return double(hits.zf[cand_[k]]); };
        const auto alphaAt = [&](std::size_t k) {
            return na ? hits.alpha[cand_[k] * std::size_t(na)] : 0.0f;
        };
        // Each depth group is one alpha group at least: more depth groups than `most` alone
        // answer without the alphas' sorts (the caller only compares the count with `most`).
        fronts = count(frontAt, alphaAt, cand_.size(), false);
        if (fronts > std::size_t(most)) return fronts;
        fronts = count(frontAt, alphaAt, cand_.size());
    } else {
        depth_.clear();
        for (std::uint32_t i : cand_)
            depth_.emplace_back(hits.zf[i], na ? hits.alpha[i * std::size_t(na)] : 0.0f);
        std::sort(depth_.begin(), depth_.end(), byDepth);
        fronts = count(depthOf, alphaOf, depth_.size());
    }
    if (fronts > std::size_t(most)) return fronts;
    depth_.clear();
    for (std::uint32_t i : cand_)
        depth_.emplace_back(hits.zb[i], na ? hits.alpha[i * std::size_t(na)] : 0.0f);
    std::sort(depth_.begin(), depth_.end(), byDepth);
    return std::max(fronts, count(depthOf, alphaOf, depth_.size()));
}

void VolumeBinner::prepare(std::size_t na, std::size_t nv) {
    const std::size_t nb = bound_.size() - 1, ns = slots();
    stride_ = 3 + 2 * (na + nv) + nv;
    if (acc_.size() < ns * stride_) acc_.resize(ns * stride_);
    if (first_.size() < ns) first_.resize(ns);
    if (slotCovered_.size() < ns) slotCovered_.resize(ns);
    if (covered_.size() < nb) {
        covered_.resize(nb);
        legacy_.resize(nb);
    }
}

bool VolumeBinner::bin(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                       const HitLayout& layout, const CollapseOptions& options, PixelHits& out,
                       std::vector<std::uint32_t>& source, WorkMeter& meter) {
    const int K = options.maxSamples;
    // One pass over the hits: the candidates, their sort keys (written field by field: a whole
    // record built and copied stalls on its store) and whether they share one (flags, id).
    cand_.clear();
    keys_.resize(hits.size());
    bool oneKey = true;
    std::size_t validHits = 0;
    for (std::uint32_t i = 0; i < hits.size(); ++i) {
        validHits += valid[i];
        if (!valid[i] || !isCandidate(hits, i, options)) continue;
        SortKey& key = keys_[cand_.size()];
        key.id = hits.id[i];
        key.depth =
            std::uint64_t(detail::orderedBits(hits.zf[i])) << 32 | detail::orderedBits(hits.zb[i]);
        key.flags = hits.flags[i];
        key.hit = i;
        oneKey = oneKey && key.flags == keys_[0].flags && key.id == keys_[0].id;
        cand_.push_back(i);
    }
    keys_.resize(cand_.size());
    others_ = validHits > cand_.size();
    // Below K = 4 there would be one bin, and the search's measured merges do better (K = 1 on
    // denseImage: 1e-6 against 9e-4).
    if (K < kBinsPerLimit ||
        cand_.size() < std::max<std::size_t>(kMinCandidates, 4 * std::size_t(K)))
        return false;
    const std::size_t na = std::size_t(layout.alphaCount), nv = std::size_t(layout.valueCount());
    // The total order with flags and id first, so that each (flags, id) is one range: by keys
    // of the leading fields, the full comparison only where they tie.
    const auto less = [&](const SortKey& x, const SortKey& y) {
        if (x.flags != y.flags) return x.flags < y.flags;
        if (x.id != y.id) return x.id < y.id;
        if (x.depth != y.depth) return x.depth < y.depth;
        const std::uint32_t a = x.hit, b = y.hit;
        if (hits.mask[a] != hits.mask[b]) return hits.mask[a] < hits.mask[b];
        if (int c = compareFloats(&hits.alpha[a * na], &hits.alpha[b * na], na)) return c < 0;
        if (int c = compareFloats(hits.value.data() + a * nv, hits.value.data() + b * nv, nv))
            return c < 0;
        return a < b;
    };
    if (oneKey) {
        // By Z (buckets by Z's ordered bits, radix passes where they crowd), then the rest of
        // the order where Zs tie: the one order `less` defines.
        // The records stay in place while 8-byte (Z bits, position) keys are sorted (the same
        // stable order), then move once.
        const auto front = [](const SortKey& k) { return std::uint32_t(k.depth >> 32); };
        frontKey_.resize(keys_.size());
        for (std::size_t k = 0; k < keys_.size(); ++k)
            frontKey_[k] = std::uint64_t(front(keys_[k])) << 32 | k;
        bucketSort(
            frontKey_, keyScratch_, buckets_,
            [](std::uint64_t r) { return std::uint32_t(r >> 32); },
            [](std::uint64_t r) { return double(std::uint32_t(r >> 32)); });
        sortScratch_.resize(keys_.size());
        for (std::size_t k = 0; k < keys_.size(); ++k)
            sortScratch_[k] = keys_[std::uint32_t(frontKey_[k])];
        keys_.swap(sortScratch_);
        for (std::size_t a = 0, b = 0; a < keys_.size(); a = b) {
            for (b = a + 1; b < keys_.size() && front(keys_[b]) == front(keys_[a]);) ++b;
            if (b - a > 1)
                std::sort(keys_.begin() + std::ptrdiff_t(a), keys_.begin() + std::ptrdiff_t(b),
                          less);
        }
    } else {
        std::sort(keys_.begin(), keys_.end(), less);
    }
    // One pass over the sorted candidates: their order, logarithms, mask bits and which hits they
    // are.
    meter.add(cand_.size());
    logT_.resize(cand_.size() * na);
    binned_.assign(hits.size(), 0);
    bits_.resize(cand_.size());
    const double* halfLogT = halfLogTransmittances();
    for (std::size_t k = 0; k < cand_.size(); ++k) {
        const std::uint32_t i = keys_[k].hit;
        cand_[k] = i;
        binned_[i] = 1;
        const Mask m = effectiveMask(hits.mask[i]);
        bits_[k] = (m & (m - 1)) == 0 ? int(m != 0) : bitCount(m); // one bit: no count
        for (std::size_t a = 0; a < na; ++a)
            logT_[k * na + a] = logTransmittance(hits.alpha[i * na + a], halfLogT);
    }
    // Runs of touching or overlapping candidates; when no other hit lies inside one and the keys
    // would cluster the candidates into K or fewer, the clustering does well alone.
    const bool inside = makeRuns(hits, valid);
    meter.add(hits.size());
    if (!inside && depthGroups(hits, options, K) <= std::size_t(K)) return false;
    // Other hits cut only their own subpixels; where pieces also overlap in a subpixel (the
    // sub-bins), every subpixel as before.
    const Outcome first = binAt(hits, valid, layout, options, true, out, source, meter);
    if (first != Outcome::Overlapped) return first == Outcome::Binned;
    return binAt(hits, valid, layout, options, false, out, source, meter) == Outcome::Binned;
}

VolumeBinner::Outcome VolumeBinner::binAt(const PixelHits& hits,
                                          const std::vector<std::uint8_t>& valid,
                                          const HitLayout& layout, const CollapseOptions& options,
                                          bool perSubpixel, PixelHits& out,
                                          std::vector<std::uint32_t>& source, WorkMeter& meter) {
    const int K = options.maxSamples;
    const std::size_t na = std::size_t(layout.alphaCount), nv = std::size_t(layout.valueCount());
    boundaries(hits, valid, std::max(1, K / kBinsPerLimit), perSubpixel, meter);
    if (bound_.size() - 1 > cand_.size() / 2) return Outcome::GaveUp;
    // Each subpixel cut splits every piece it meets in its subpixel, so thousands of surfaces
    // inside thousands of volumes would cost their product: then the search alone (near-linear).
    if (cuts_.size() > kCutsPerCandidate * cand_.size()) return Outcome::GaveUp;

    out.clear();
    source.clear();
    for (std::uint32_t i = 0; i < hits.size(); ++i) {
        if (binned_[i]) continue;
        out.mask.push_back(hits.mask[i]);
        out.zf.push_back(hits.zf[i]);
        out.zb.push_back(hits.zb[i]);
        out.flags.push_back(hits.flags[i]);
        out.id.push_back(hits.id[i]);
        out.normal.insert(out.normal.end(), &hits.normal[3 * i], &hits.normal[3 * i] + 3);
        out.alpha.insert(out.alpha.end(), &hits.alpha[i * na], &hits.alpha[i * na] + na);
        out.value.insert(out.value.end(), hits.value.data() + i * nv,
                         hits.value.data() + i * nv + nv);
        source.push_back(i);
    }
    const std::size_t kept = out.size();

    prepare(na, nv);
    groups_.clear();
    groupSum_.clear();
    std::uint32_t key = 0;
    for (std::size_t begin = 0; begin < cand_.size(); ++key) {
        std::size_t end = begin + 1;
        while (end < cand_.size() && hits.flags[cand_[end]] == hits.flags[cand_[begin]] &&
               hits.id[cand_[end]] == hits.id[cand_[begin]])
            ++end;
        if (accumulate(hits, layout, begin, end, false, meter)) {
            if (!cuts_.empty()) return Outcome::Overlapped;
            // Overlapping pieces: composited on finer sub-bins (coincident within one, front over
            // back across them), then folded back onto the bins.
            refine(meter);
            prepare(na, nv);
            accumulate(hits, layout, begin, end, true, meter);
            fold(layout);
        }
        group(layout, options, key, meter);
        begin = end;
    }
    if (groups_.size() >= cand_.size()) return Outcome::GaveUp;
    reduce(std::size_t(std::max<long>(long(K) - long(kept), 1)), int(na + nv), meter);
    write(hits, int(na), int(nv), out, source);
    return Outcome::Binned;
}

} // namespace deep::detail
