// holdout(): per pixel, cut src at every depth where either image has a boundary, partition the
// subpixels by every mask, composite each subpixel group exactly with the holdout as matte
// (composite_kernel, with per-sample contributions), and rebuild src's pieces so that they add
// the same amounts when composited on their own.
#include "composite_kernel.h"
#include "holdout_front.h"
#include "holdout_run.h"
#include "image_rows.h"
#include "op_support.h"
#include "subpixel_groups.h"

#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/holdout.h>
#include <deep/image_builder.h>
#include <deep/sample_split.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

namespace deep {
namespace {

using detail::SampleContributions;
using detail::SampleSet;

// Sorts [first, last) stably: by insertion when short (no allocation; a pixel's pieces and
// samples come nearly in depth order), else std::stable_sort. The order is the same either way.
template <typename It, typename Less>
void stableSortNearlySorted(It first, It last, Less less) {
    if (last - first > 64) {
        std::stable_sort(first, last, less);
        return;
    }
    for (It i = first; i != last; ++i) {
        auto v = std::move(*i);
        It j = i;
        for (; j != first && less(v, *(j - 1)); --j) *j = std::move(*(j - 1));
        *j = std::move(v);
    }
}

// One src piece: a source sample cut to [zf, zb] (fractions xu..xv of it).
struct Piece {
    double zf, zb, xu, xv;
    std::size_t source;
    bool point = false; // an opaque log piece: written as a point at its front (exactly equivalent)
};

struct Scratch {
    std::vector<double> depths;
    std::vector<Piece> pieces;
    std::vector<std::size_t> held; // holdout sample indices in the pixel
    std::vector<Mask> groups;
    // Kernel input for one alpha group and subpixel group: src pieces first, then holdout samples.
    std::vector<double> kzf, kzb, ka, kc;
    std::vector<std::uint8_t> kkind;
    std::vector<std::uint32_t> index;
    std::vector<double> contribAlpha, contribColor, out;
    std::vector<std::size_t> slot; // positions (in kernel index order) of one depth slot's pieces
    std::vector<double> sz, szb, sa, sc, sca, scc, starget, slimit; // solveSlot's small composite
    std::vector<std::uint8_t> skind;
    std::vector<std::uint32_t> sidx;
    // Rebuilt values per (piece, group): all channels of src.
    std::vector<float> values;         // pieces * groups * channels
    std::vector<std::uint8_t> present; // pieces * groups: the piece covers the group
    std::vector<SplitAlpha> split;     // per piece: its share of its sample (one alpha group)
    std::vector<std::uint32_t> merged; // the kernel's depth order, merged from its two parts
    detail::KernelScratch kernel;
    detail::FrontScratch front; // the approximations' (holdout_front.h)
    SampleBlock block; // the samples of every block of pixels this thread made
    bool blockReady = false;
};

class Holdout {
public:
    Holdout(const DeepImage& src, const DeepImage& mask, const WorkLimits& limits)
        : src_(src), mask_(mask), limits_(limits) {
        maskAlpha_ = mask.findChannel("A");
        if (maskAlpha_ >= 0 && mask.channels()[std::size_t(maskAlpha_)].type == ChannelType::Uint)
            maskAlpha_ = -1;
        // Alpha groups of src: each alpha channel with its colour channels; colour without alpha
        // is emission only.
        for (int c = 0; c < src.channelCount(); ++c) {
            const Channel& ch = src.channels()[std::size_t(c)];
            if (ch.type == ChannelType::Uint) continue;
            const int a = ch.role == ChannelRole::Alpha ? c : ch.alpha;
            auto it = std::find_if(groups_.begin(), groups_.end(),
                                   [&](const Group& g) { return g.alpha == a; });
            if (it == groups_.end()) {
                groups_.push_back({a, {}});
                it = groups_.end() - 1;
            }
            if (ch.role != ChannelRole::Alpha) it->colors.push_back(c);
        }
    }

    void pixel(int x, int y, Scratch& s, SampleBlock& out) {
        const SampleRange r = src_.samples(x, y);
        s.held.clear();
        if (mask_.contains(x, y)) {
            const SampleRange h = mask_.samples(x, y);
            for (std::size_t k = h.begin; k < h.end(); ++k)
                if (usableDepths(mask_.zFront()[k], mask_.zBack()[k])) s.held.push_back(k);
        }
        if (s.held.empty()) {
            copyThrough(r, out);
            return;
        }
        cutPieces(x, y, r, s);
        partition(s);
        const std::size_t np = s.pieces.size(), ng = s.groups.size(),
                          nch = std::size_t(src_.channelCount());
        if (limits_.maxPiecesPerPixel && std::uint64_t(np) * ng > limits_.maxPiecesPerPixel)
            tooMuchWork(
                x, y, r.count + s.held.size(),
                detail::piecesOverLimit(limits_.maxPiecesPerPixel, " times subpixel groups"));
        s.kernel.steps = 0;
        s.kernel.stepLimit = limits_.maxStepsPerPixel;
        try {
            rebuildPixel(s, np, ng, nch);
        } catch (const detail::StepLimitExceeded& e) {
            tooMuchWork(x, y, r.count + s.held.size(), detail::stepsOverLimit(e.limit));
        }
        emit(s, out);
    }

private:
    [[noreturn]] static void tooMuchWork(int x, int y, std::size_t count, const std::string& what) {
        detail::throwOverWorkLimit("holdout: ", x, y, count, what);
    }

    void rebuildPixel(Scratch& s, std::size_t np, std::size_t ng, std::size_t nch) {
        s.values.assign(np * ng * nch, 0.0f);
        s.present.assign(np * ng, 0);
        for (std::size_t i = 0; i < np; ++i)
            for (std::size_t g = 0; g < ng; ++g)
                s.present[i * ng + g] =
                    (effectiveMask(src_.masks()[s.pieces[i].source]) & s.groups[g]) != 0;
        // Ids and other channels untouched by compositing are copied.
        for (std::size_t i = 0; i < np; ++i)
            for (std::size_t c = 0; c < nch; ++c)
                if (src_.channels()[c].type == ChannelType::Uint) {
                    float v;
                    std::memcpy(&v, &src_.uintData(int(c))[s.pieces[i].source], sizeof v);
                    for (std::size_t g = 0; g < ng; ++g) s.values[(i * ng + g) * nch + c] = v;
                }
        for (const Group& grp : groups_) {
            // A piece's share of its sample's alpha is the same in every subpixel group.
            s.split.resize(np);
            for (std::size_t i = 0; i < np; ++i) {
                const std::size_t k = s.pieces[i].source;
                const double a = grp.alpha >= 0 ? clamp01(src_.channelData(grp.alpha)[k]) : 0.0;
                s.split[i] = splitFraction(a, isHardSurface(src_.flags()[k]), s.pieces[i].xu,
                                           s.pieces[i].xv);
            }
            for (std::size_t g = 0; g < ng; ++g) rebuild(grp, g, s);
        }
    }

    struct Group {
        int alpha;
        std::vector<int> colors;
    };

    void copyThrough(const SampleRange& r, SampleBlock& out) {
        for (std::size_t k = r.begin; k < r.end(); ++k) {
            out.zFront.push_back(src_.zFront()[k]);
            out.zBack.push_back(src_.zBack()[k]);
            out.masks.push_back(src_.masks()[k]);
            out.flags.push_back(src_.flags()[k]);
            for (int c = 0; c < src_.channelCount(); ++c) {
                if (src_.channels()[std::size_t(c)].type == ChannelType::Uint)
                    out.uintValues[std::size_t(c)].push_back(src_.uintData(c)[k]);
                else
                    out.floatValues[std::size_t(c)].push_back(src_.channelData(c)[k]);
            }
        }
        out.endPixel();
    }

    // src samples cut at every boundary of either image in the pixel.
    void cutPieces(int x, int y, const SampleRange& r, Scratch& s) {
        s.depths.clear();
        auto addDepths = [&](float a, float b) {
            s.depths.push_back(std::min(a, b));
            s.depths.push_back(std::max(a, b));
        };
        for (std::size_t k = r.begin; k < r.end(); ++k)
            addDepths(src_.zFront()[k], src_.zBack()[k]);
        for (std::size_t k : s.held) addDepths(mask_.zFront()[k], mask_.zBack()[k]);
        std::sort(s.depths.begin(), s.depths.end());
        s.depths.erase(std::unique(s.depths.begin(), s.depths.end()), s.depths.end());
        s.pieces.clear();
        for (std::size_t k = r.begin; k < r.end(); ++k) {
            const float zf = src_.zFront()[k], zb = src_.zBack()[k];
            if (!usableDepths(zf, zb)) continue;
            const double f = std::min(zf, zb), b = std::max(zf, zb);
            const bool point = f == b || std::isinf(b);
            const auto first =
                point ? s.depths.end() : std::upper_bound(s.depths.begin(), s.depths.end(), f);
            const auto end = point ? first : std::upper_bound(first, s.depths.end(), b);
            const std::size_t n = point ? 1 : std::size_t(end - first);
            if (limits_.maxPiecesPerPixel && s.pieces.size() + n > limits_.maxPiecesPerPixel)
                tooMuchWork(x, y, r.count + s.held.size(),
                            detail::piecesOverLimit(limits_.maxPiecesPerPixel));
            if (point) {
                s.pieces.push_back({f, f == b ? b : f, 0.0, 1.0, k});
                continue;
            }
            double u = f;
            for (auto it = first; it != end; ++it) {
                s.pieces.push_back(
                    {u, *it, (u - f) / (b - f), *it == b ? 1.0 : (*it - f) / (b - f), k});
                u = *it;
            }
        }
        stableSortNearlySorted(s.pieces.begin(), s.pieces.end(),
                               [](const Piece& a, const Piece& b) {
                                   return a.zf < b.zf || (a.zf == b.zf && a.zb < b.zb);
                               });
    }

    void partition(Scratch& s) {
        s.groups.assign(1, kMaskFull);
        auto refine = [&](Mask m) { detail::splitSubpixelGroups(s.groups, effectiveMask(m)); };
        for (const Piece& p : s.pieces) refine(src_.masks()[p.source]);
        for (std::size_t k : s.held) refine(mask_.masks()[k]);
    }

    // Flatten's policy (docs/robustness.md): a NaN depth or a front at -inf drops the sample.
    static bool usableDepths(float zf, float zb) {
        return !std::isnan(zf) && !std::isnan(zb) &&
               std::min(zf, zb) != -std::numeric_limits<float>::infinity();
    }
    static double clamp01(float a) {
        return std::isfinite(a) ? std::min(1.0, std::max(0.0, double(a))) : 0.0;
    }

    // One alpha group in one subpixel group: exact composite with the holdout as matte, then the
    // src pieces' new alpha and colour from their contributions.
    void rebuild(const Group& grp, std::size_t g, Scratch& s) {
        const std::size_t np = s.pieces.size(), ng = s.groups.size();
        const int nc = int(grp.colors.size());
        s.kzf.clear();
        s.kzb.clear();
        s.ka.clear();
        s.kc.clear();
        s.kkind.clear();
        std::vector<std::uint32_t>& pieceOf =
            scratchPieceOf_; // kernel entry -> piece, or ~0 for holdout
        pieceOf.clear();
        for (std::size_t i = 0; i < np; ++i) {
            if (!s.present[i * ng + g]) continue;
            const Piece& p = s.pieces[i];
            const Flags f = src_.flags()[p.source];
            const SplitAlpha& sp = s.split[i];
            s.kzf.push_back(p.zf);
            s.kzb.push_back(!isHardSurface(f) && sp.alpha >= 1.0 ? p.zf : p.zb);
            if (&grp == &groups_.front() && !isHardSurface(f) && sp.alpha >= 1.0)
                s.pieces[i].point = true;
            s.ka.push_back(sp.alpha);
            // Matte src pieces absorb like any sample here (their share of absorption becomes
            // their rebuilt alpha) and emit nothing; the matte flag stays on the output.
            s.kkind.push_back(isHardSurface(f) ? detail::kKindHard : 0);
            for (int c : grp.colors) {
                const double v = src_.channelData(c)[p.source];
                const double factor = grp.alpha >= 0 ? sp.colorFactor : p.xv - p.xu;
                s.kc.push_back(isMatte(f) || !std::isfinite(v) ? 0.0 : v * factor);
            }
            pieceOf.push_back(std::uint32_t(i));
        }
        const std::size_t pieces = s.kzf.size();
        for (std::size_t k : s.held) {
            if (!(effectiveMask(mask_.masks()[k]) & s.groups[g])) continue;
            const Flags f = mask_.flags()[k];
            const double a = maskAlpha_ >= 0 ? clamp01(mask_.channelData(maskAlpha_)[k]) : 0.0;
            const float zf = std::min(mask_.zFront()[k], mask_.zBack()[k]);
            const float zb = std::max(mask_.zFront()[k], mask_.zBack()[k]);
            s.kzf.push_back(zf);
            s.kzb.push_back(!isHardSurface(f) && a >= 1.0 ? zf : (std::isinf(zb) ? zf : zb));
            s.ka.push_back(a);
            s.kkind.push_back(
                std::uint8_t(detail::kKindMatte | (isHardSurface(f) ? detail::kKindHard : 0)));
            for (int c = 0; c < nc; ++c) s.kc.push_back(0.0);
            pieceOf.push_back(~std::uint32_t(0));
        }
        const std::size_t n = s.kzf.size();
        s.index.resize(n);
        std::iota(s.index.begin(), s.index.end(), 0u);
        // The stable depth order of all entries: each part sorted, then merged (pieces first on
        // ties, as one stable sort of pieces then holdout samples orders them).
        const auto before = [&](std::uint32_t a, std::uint32_t b) {
            return s.kzf[a] < s.kzf[b] || (s.kzf[a] == s.kzf[b] && s.kzb[a] < s.kzb[b]);
        };
        const auto split = s.index.begin() + std::ptrdiff_t(pieces);
        stableSortNearlySorted(s.index.begin(), split, before);
        stableSortNearlySorted(split, s.index.end(), before);
        s.merged.resize(n);
        std::merge(s.index.begin(), split, split, s.index.end(), s.merged.begin(), before);
        s.index.swap(s.merged);
        s.contribAlpha.resize(n);
        s.contribColor.resize(n * std::size_t(nc));
        s.out.resize(std::size_t(nc));
        const SampleSet set{s.kzf.data(), s.kzb.data(),   s.ka.data(),
                            s.kc.data(),  s.kkind.data(), nc};
        const SampleContributions contrib{s.contribAlpha.data(), s.contribColor.data()};
        detail::composite(set, s.index.data(), n, 0, s.out.data(), s.kernel, &contrib);

        // In depth order, each piece must add its contribution under the transmittance P of the
        // rebuilt pieces in front of it. A lone piece: alpha' = alpha_k / P, colour' = colour_k /
        // P. Coincident pieces (one depth slot) composite together by the merge rule, so the slot's
        // absorption A' = sum alpha_k / P is shared out as optical depth in proportion to alpha_k.
        double P = 1.0;
        s.slot.clear();
        for (std::size_t k = 0; k <= n; ++k) {
            const bool isPiece = k < n && pieceOf[s.index[k]] != ~std::uint32_t(0);
            if (isPiece && !s.slot.empty()) {
                // Slots by the kernel's depths: an opaque log piece is a point at its front there.
                const std::uint32_t a = s.index[s.slot.front()], b = s.index[k];
                if (s.kzf[a] == s.kzf[b] && s.kzb[a] == s.kzb[b]) {
                    s.slot.push_back(k);
                    continue;
                }
            }
            if (!s.slot.empty()) P = rebuildSlot(grp, g, s, pieceOf, P);
            s.slot.clear();
            if (isPiece) s.slot.push_back(k);
        }
    }

    // Writes the rebuilt values of the coincident pieces in s.slot; returns P behind them.
    double rebuildSlot(const Group& grp, std::size_t g, Scratch& s,
                       const std::vector<std::uint32_t>& pieceOf, double P) {
        const std::size_t ng = s.groups.size(), nch = std::size_t(src_.channelCount());
        const int nc = int(grp.colors.size());
        auto values = [&](std::size_t k) {
            return s.values.data() + (pieceOf[s.index[k]] * ng + g) * nch;
        };
        auto color = [&](std::size_t k, int c) {
            return s.contribColor[k * std::size_t(nc) + std::size_t(c)];
        };
        if (!(P > 0.0)) {
            for (std::size_t k : s.slot) {
                float* v = values(k);
                if (grp.alpha >= 0) v[grp.alpha] = 0.0f;
                for (int c = 0; c < nc; ++c) v[grp.colors[std::size_t(c)]] = 0.0f;
            }
            return 0.0;
        }
        if (s.slot.size() == 1 || grp.alpha < 0) {
            double keep = 1.0;
            for (std::size_t k : s.slot) {
                float* v = values(k);
                const float a = float(std::min(1.0, std::max(0.0, s.contribAlpha[k] / P)));
                if (grp.alpha >= 0) v[grp.alpha] = a;
                for (int c = 0; c < nc; ++c) v[grp.colors[std::size_t(c)]] = float(color(k, c) / P);
                keep *= 1.0 - double(a); // what flattening the stored value will see
            }
            return grp.alpha >= 0 ? P * keep : P;
        }
        bool hardThick = false;
        for (std::size_t k : s.slot) {
            const std::uint32_t e = s.index[k];
            hardThick = hardThick || ((s.kkind[e] & detail::kKindHard) && s.kzb[e] > s.kzf[e]);
        }
        if (hardThick) return solveSlot(grp, g, s, pieceOf, P);
        double sum = 0.0;
        for (std::size_t k : s.slot) sum += std::max(0.0, s.contribAlpha[k]);
        // An opaque slot cannot share unequally among opaque pieces: keep it just below 1.
        const double A = std::min(sum / P, 1.0 - 1e-7);
        const double U = -std::log1p(-A);
        double keep = 1.0;
        for (std::size_t k : s.slot) {
            float* v = values(k);
            const double ak = std::max(0.0, s.contribAlpha[k]);
            const double u = sum > 0.0 ? U * ak / sum : 0.0;
            const double a = -std::expm1(-u);
            // The merge rule gives piece k the share (u / a) * A / U of its colour per unit.
            double share;
            if (U <= 0.0)
                share = 1.0;
            else if (a > 0.0)
                share = (u / a) * A / U;
            else
                share = A / U;
            v[grp.alpha] = float(a);
            for (int c = 0; c < nc; ++c)
                v[grp.colors[std::size_t(c)]] = float(color(k, c) / (P * share));
            keep *= 1.0 - double(float(a));
        }
        return P * keep;
    }

    // Coincident pieces spanning one interval with hard surfaces among them: the output's flatten
    // composites them by the linear overlap model, so their alphas are solved for numerically
    // (multiplicative fixed point: each piece's contribution rises with its own alpha) until
    // each adds its target under P; colours then follow from each piece's emission weight.
    double solveSlot(const Group& grp, std::size_t g, Scratch& s,
                     const std::vector<std::uint32_t>& pieceOf, double P) {
        const std::size_t ng = s.groups.size(), nch = std::size_t(src_.channelCount()),
                          m = s.slot.size();
        const int nc = int(grp.colors.size());
        auto &zf = s.sz, &zb = s.szb, &a = s.sa, &col = s.sc, &ca = s.sca, &cc = s.scc;
        auto& kind = s.skind;
        auto& idx = s.sidx;
        zf.resize(m), zb.resize(m), a.resize(m), col.resize(m), ca.resize(m), cc.resize(m),
            kind.resize(m), idx.resize(m);
        std::vector<double>& target = s.starget;
        std::vector<double>& limit = s.slimit;
        target.resize(m);
        limit.resize(m);
        for (std::size_t q = 0; q < m; ++q) {
            const std::uint32_t e = s.index[s.slot[q]];
            zf[q] = s.kzf[e];
            zb[q] = s.kzb[e];
            kind[q] = s.kkind[e] & detail::kKindHard;
            target[q] = std::max(0.0, s.contribAlpha[s.slot[q]]) / P;
            // A thick log piece must stay below alpha 1 here (at 1 it is a point, not a ramp).
            limit[q] = kind[q] ? 1.0 : double(std::nextafter(1.0f, 0.0f));
            // The piece's own alpha is the answer when no holdout shares the slot: start there.
            a[q] = std::min(limit[q], s.ka[e]);
            idx[q] = std::uint32_t(q);
        }
        const detail::SampleSet set{zf.data(), zb.data(), a.data(), col.data(), kind.data(), 1};
        const detail::SampleContributions contrib{ca.data(), cc.data()};
        double out;
        for (int iter = 0; iter < 60; ++iter) {
            for (std::size_t q = 0; q < m; ++q) col[q] = a[q];
            detail::composite(set, idx.data(), m, 0, &out, s.kernel, &contrib);
            double worst = 0.0;
            for (std::size_t q = 0; q < m; ++q) {
                if (target[q] <= 0.0) {
                    a[q] = 0.0;
                    continue;
                }
                worst = std::max(worst, std::fabs(ca[q] - target[q]));
                if (ca[q] > 0.0) a[q] = std::min(limit[q], a[q] * target[q] / ca[q]);
            }
            if (worst < 1e-9) break;
        }
        // Emission weight per unit colour-per-alpha at the solved alphas.
        for (std::size_t q = 0; q < m; ++q) col[q] = a[q] > 0.0 ? a[q] : 1.0;
        detail::composite(set, idx.data(), m, 0, &out, s.kernel, &contrib);
        double keep = 1.0;
        for (std::size_t q = 0; q < m; ++q) {
            const std::size_t k = s.slot[q];
            float* v = s.values.data() + (pieceOf[s.index[k]] * ng + g) * nch;
            v[grp.alpha] = float(a[q]);
            const double weight =
                cc[q] > 0.0 ? cc[q] / col[q] : 0.0; // contribution per unit colour
            for (int c = 0; c < nc; ++c) {
                const double t = s.contribColor[k * std::size_t(nc) + std::size_t(c)];
                v[grp.colors[std::size_t(c)]] = weight > 0.0 ? float(t / (P * weight)) : 0.0f;
            }
            keep *= 1.0 - double(float(a[q])); // what flattening the stored value will see
        }
        return P * keep;
    }

    // One output sample per piece and run of groups with identical values (masks OR'd).
    void emit(Scratch& s, SampleBlock& out) {
        const std::size_t np = s.pieces.size(), ng = s.groups.size(),
                          nch = std::size_t(src_.channelCount());
        std::vector<std::uint8_t>& done = scratchDone_;
        for (std::size_t i = 0; i < np; ++i) {
            done.assign(ng, 0);
            const Piece& p = s.pieces[i];
            const Flags f = src_.flags()[p.source];
            for (std::size_t g = 0; g < ng; ++g) {
                if (!s.present[i * ng + g] || done[g]) continue;
                const float* v = s.values.data() + (i * ng + g) * nch;
                Mask m = 0;
                for (std::size_t h = g; h < ng; ++h)
                    if (s.present[i * ng + h] && !done[h] &&
                        (nch == 0 || // no channels: no values (and memcmp may not take null)
                         std::memcmp(v, s.values.data() + (i * ng + h) * nch,
                                     nch * sizeof(float)) == 0)) {
                        m |= s.groups[h];
                        done[h] = 1;
                    }
                bool empty = !isMatte(f);
                for (std::size_t c = 0; c < nch && empty; ++c)
                    if (src_.channels()[c].type != ChannelType::Uint && v[c] != 0.0f) empty = false;
                if (isMatte(f) && src_.channelCount() > 0) {
                    empty = true;
                    for (const Group& grp : groups_)
                        if (grp.alpha >= 0 && v[grp.alpha] != 0.0f) empty = false;
                }
                if (empty) continue;
                const Mask srcMask = src_.masks()[p.source];
                m &= effectiveMask(srcMask);
                out.zFront.push_back(float(p.zf));
                out.zBack.push_back(float(p.point ? p.zf : p.zb));
                out.masks.push_back(m == kMaskFull && srcMask == 0 ? 0 : m);
                out.flags.push_back(f);
                for (std::size_t c = 0; c < nch; ++c) {
                    if (src_.channels()[c].type == ChannelType::Uint) {
                        std::uint32_t u;
                        std::memcpy(&u, &v[c], sizeof u);
                        out.uintValues[c].push_back(u);
                    } else
                        out.floatValues[c].push_back(v[c]);
                }
            }
        }
        out.endPixel();
    }

    const DeepImage& src_;
    const DeepImage& mask_;
    WorkLimits limits_;
    int maskAlpha_ = -1;
    std::vector<Group> groups_;
    static thread_local std::vector<std::uint32_t> scratchPieceOf_;
    static thread_local std::vector<std::uint8_t> scratchDone_;
};

thread_local std::vector<std::uint32_t> Holdout::scratchPieceOf_;
thread_local std::vector<std::uint8_t> Holdout::scratchDone_;

// Pixels a unit of parallel work (about 36 K result samples on 16 samples a pixel).
constexpr std::size_t kPixelsPerBlock = 256;

} // namespace

namespace detail {

struct HoldoutRun::Buffers {
    tbb::enumerable_thread_specific<Scratch> scratch;
    std::vector<Channel> channels; // of the result the scratch blocks were made for
    std::vector<BlockSlice> parts;
};

HoldoutRun::HoldoutRun() : buffers_(std::make_unique<Buffers>()) {}
HoldoutRun::~HoldoutRun() = default;

void HoldoutRun::operator()(const DeepImage& src, const DeepImage& mask,
                            const HoldoutOptions& options, DeepImage& result) {
    Buffers& buf = *buffers_;
    const int width = src.width();
    Holdout worker(src, mask, options.limits);
    const bool approximate = options.method != HoldoutMethod::Exact;
    const FrontHoldout front(src, mask, options.limits, options.method);
    // Rebuilt alphas and colors are not half-representable: half channels become float (the
    // approximations keep src's types: their error is far above half's rounding).
    std::vector<Channel> channels = src.channels();
    for (Channel& c : channels)
        if (c.type == ChannelType::Half && !approximate) c.type = ChannelType::Float;
    if (!sameChannels(channels, buf.channels)) {
        buf.scratch.clear();
        buf.channels = channels;
    }
    for (Scratch& s : buf.scratch) s.block.clear();
    DeepImage shape = emptyLike(src, src.dataWindow(), channels);
    shape.setHasZBack(src.hasZBack() || mask.hasZBack());
    shape.setHasMasks(false); // masks when src has them or a cut made one (assembleSlices)
    // Blocks of pixels, not of rows: a streamed block is often one row, and its pixels are
    // independent, so the work stays parallel however few rows a call gets.
    const std::size_t pixels = src.pixelCount(),
                      blocks = (pixels + kPixelsPerBlock - 1) / kPixelsPerBlock;
    std::vector<BlockSlice>& parts = buf.parts;
    parts.assign(blocks, BlockSlice{});
    ProgressReporter progress(options.progress, blocks);
    parallelFor(blocks, options.threads, 1, [&](const tbb::blocked_range<std::size_t>& r) {
        Scratch& s = buf.scratch.local();
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            if (progress.cancelled()) return;
            // Each thread appends its blocks of pixels to one block of its own, kept from call to
            // call and copied once into the image.
            if (!s.blockReady) {
                s.block = SampleBlock(channels);
                s.blockReady = true;
            }
            const std::size_t begin = b * kPixelsPerBlock,
                              end = std::min(pixels, (b + 1) * kPixelsPerBlock);
            parts[b] = {&s.block, s.block.pixelCount(), end - begin, s.block.sampleCount()};
            for (std::size_t p = begin; p < end; ++p) {
                const int x = src.dataWindow().min.x + int(p % std::size_t(width)),
                          y = src.dataWindow().min.y + int(p / std::size_t(width));
                if (approximate)
                    front.pixel(x, y, s.front, s.block);
                else
                    worker.pixel(x, y, s, s.block);
            }
            if (!progress.step()) return;
        }
    });
    progress.throwIfCancelled("holdout");
    assembleSlices(shape, parts, result, {options.threads, {}});
    bool masks = src.hasMasks();
    for (std::size_t i = 0; i < result.sampleCount() && !masks; ++i) masks = result.masks()[i] != 0;
    result.setHasMasks(masks);
    result.setState(measureState(result, {options.threads, {}}).state);
}

} // namespace detail

DeepImage holdout(const DeepImage& src, const DeepImage& mask, const HoldoutOptions& options) {
    detail::HoldoutRun run;
    DeepImage result;
    run(src, mask, options, result);
    return result;
}

} // namespace deep
