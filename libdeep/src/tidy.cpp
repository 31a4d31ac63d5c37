#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/image_builder.h>
#include <deep/sample_split.h>
#include <deep/tidy.h>

#include "op_support.h"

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

// A piece of an input sample over [zf, zb], before it is written out.
struct Piece {
    double zf, zb;
    std::uint32_t source; // sample index in the image
    double xu, xv;        // the piece as depth fractions of its source
};

// What one thread's pixels repaired and did.
struct Repairs {
    std::size_t dropped = 0, swapped = 0, splits = 0, merges = 0;
    std::size_t endless = 0, nonFinite = 0, alphaClamped = 0;
};

struct Scratch {
    std::vector<std::uint32_t> order;
    std::vector<double> depths, front, back;
    std::vector<Piece> pieces;
    std::vector<double> alpha, value; // per piece: per alpha channel, per channel
};

class Tidier {
public:
    Tidier(const DeepImage& image, std::uint64_t maxPieces) : image_(image), maxPieces_(maxPieces) {
        for (int c = 0; c < image.channelCount(); ++c) {
            const Channel& ch = image.channels()[std::size_t(c)];
            if (ch.role == ChannelRole::Alpha) alphas_.push_back(c);
        }
    }

    void pixel(std::size_t p, Scratch& s, SampleBlock& out, Repairs& rep) {
        const SampleRange r = image_.samples(p);
        const float* zf = image_.zFront();
        const float* zb = image_.zBack();
        s.order.clear();
        s.front.clear();
        s.back.clear();
        for (std::uint32_t i = 0; i < r.count; ++i) {
            const std::size_t k = r.begin + i;
            // The policy of flatten (docs/robustness.md), so that the picture does not change.
            if (std::isnan(zf[k]) || std::isnan(zb[k]) ||
                std::min(zf[k], zb[k]) == -std::numeric_limits<float>::infinity()) {
                ++rep.dropped;
                continue;
            }
            if (zb[k] < zf[k]) ++rep.swapped;
            countValues(k, rep);
            s.order.push_back(std::uint32_t(k));
        }
        // Boundaries: every front and back in the pixel.
        s.depths.clear();
        for (std::uint32_t k : s.order) {
            s.depths.push_back(std::min(zf[k], zb[k]));
            s.depths.push_back(std::max(zf[k], zb[k]));
        }
        std::sort(s.depths.begin(), s.depths.end());
        s.depths.erase(std::unique(s.depths.begin(), s.depths.end()), s.depths.end());

        s.pieces.clear();
        for (std::uint32_t k : s.order) {
            const double f = std::min(zf[k], zb[k]), b = std::max(zf[k], zb[k]);
            const bool point = f == b || std::isinf(b);
            auto it =
                point ? s.depths.end() : std::upper_bound(s.depths.begin(), s.depths.end(), f);
            const auto end = point ? it : std::upper_bound(it, s.depths.end(), b);
            if (maxPieces_ && s.pieces.size() + (point ? 1 : std::size_t(end - it)) > maxPieces_)
                tooManyPieces(p, r.count);
            if (point) {
                if (f != b) ++rep.endless; // an endless volume: a point at its front
                s.pieces.push_back({f, f, k, 0.0, 1.0});
                continue;
            }
            double u = f;
            for (; it != end; ++it) {
                const double v = *it;
                s.pieces.push_back({u, v, k, (u - f) / (b - f), v == b ? 1.0 : (v - f) / (b - f)});
                u = v;
            }
        }
        rep.splits += s.pieces.size() - s.order.size();

        // Depth order, then a total order on the rest so that runs of mergeable pieces meet.
        std::sort(s.pieces.begin(), s.pieces.end(), [&](const Piece& a, const Piece& b) {
            if (a.zf != b.zf) return a.zf < b.zf;
            if (a.zb != b.zb) return a.zb < b.zb;
            const Flags fa = image_.flags()[a.source], fb = image_.flags()[b.source];
            if (fa != fb) return fa < fb;
            const Mask ma = effectiveMask(image_.masks()[a.source]),
                       mb = effectiveMask(image_.masks()[b.source]);
            if (ma != mb) return ma < mb;
            return a.source < b.source;
        });

        for (std::size_t i = 0; i < s.pieces.size();) {
            std::size_t e = i + 1;
            while (e < s.pieces.size() && mergeable(s.pieces[i], s.pieces[e])) ++e;
            emit(s, i, e, out);
            rep.merges += e - i - 1;
            i = e;
        }
        out.endPixel();
    }

private:
    bool mergeable(const Piece& a, const Piece& b) const {
        if (a.zf != b.zf || a.zb != b.zb) return false;
        const Flags f = image_.flags()[a.source];
        if (f != image_.flags()[b.source]) return false;
        if (a.zf != a.zb && isHardSurface(f)) return false;
        if (isAdditive(f)) return false; // fragments sum at flatten time
        if (effectiveMask(image_.masks()[a.source]) != effectiveMask(image_.masks()[b.source]))
            return false;
        for (int c = 0; c < image_.channelCount(); ++c)
            if (image_.channels()[std::size_t(c)].type == ChannelType::Uint &&
                image_.uintData(c)[a.source] != image_.uintData(c)[b.source])
                return false;
        return true;
    }

    // Values of pieces [i, e) (one piece, or coincident pieces merged by the merge rule).
    void emit(Scratch& s, std::size_t i, std::size_t e, SampleBlock& out) {
        const Piece& first = s.pieces[i];
        const std::uint32_t k0 = first.source;
        const Flags flags = image_.flags()[k0];
        const bool hard = isHardSurface(flags);
        out.zFront.push_back(float(first.zf));
        out.zBack.push_back(float(first.zb));
        out.masks.push_back(image_.masks()[k0]);
        out.flags.push_back(flags);
        const int nch = image_.channelCount();
        // Each piece's alpha per alpha channel, and colour factor per alpha channel.
        for (int c = 0; c < nch; ++c) {
            const Channel& ch = image_.channels()[std::size_t(c)];
            if (ch.type == ChannelType::Uint) {
                out.uintValues[std::size_t(c)].push_back(image_.uintData(c)[k0]);
                continue;
            }
            const int alphaChannel = ch.role == ChannelRole::Alpha ? c : ch.alpha;
            // Merge rule over the pieces: total alpha 1 - prod(1 - a_i); colour c_i / a_i
            // weighted by u_i / U (OpenEXR's rule, in double with log1p/expm1).
            double U = 0.0, color = 0.0, total = 0.0;
            std::size_t opaque = 0;
            const std::size_t n = e - i;
            for (std::size_t q = i; q < e; ++q) {
                const Piece& pc = s.pieces[q];
                const double a =
                    alphaChannel >= 0 ? clamp01(image_.channelData(alphaChannel)[pc.source]) : 0.0;
                const SplitAlpha sp = splitFraction(a, hard, pc.xu, pc.xv);
                if (n == 1) {
                    total = sp.alpha;
                    color = finiteOr0(image_.channelData(c)[pc.source]) *
                            (alphaChannel >= 0 ? sp.colorFactor : pc.xv - pc.xu);
                    break;
                }
                if (sp.alpha >= 1.0)
                    ++opaque;
                else
                    U += -std::log1p(-sp.alpha);
            }
            if (n > 1) {
                total = opaque ? 1.0 : -std::expm1(-U);
                for (std::size_t q = i; q < e; ++q) {
                    const Piece& pc = s.pieces[q];
                    const double a = alphaChannel >= 0
                                         ? clamp01(image_.channelData(alphaChannel)[pc.source])
                                         : 0.0;
                    const SplitAlpha sp = splitFraction(a, hard, pc.xu, pc.xv);
                    const double pieceColor = finiteOr0(image_.channelData(c)[pc.source]) *
                                              (alphaChannel >= 0 ? sp.colorFactor : pc.xv - pc.xu);
                    double share;
                    if (opaque)
                        share = sp.alpha >= 1.0 ? 1.0 / double(opaque) : 0.0;
                    else if (U <= 0.0)
                        share = 1.0;
                    else if (sp.alpha > 0.0)
                        share = (-std::log1p(-sp.alpha) / sp.alpha) * total / U;
                    else
                        share = total / U;
                    color += pieceColor * share;
                }
            }
            // A HALF channel holds what the file will store (op_support.h).
            out.floatValues[std::size_t(c)].push_back(
                detail::storedValue(ch.type, float(ch.role == ChannelRole::Alpha ? total : color)));
        }
    }

    static double clamp01(float a) {
        if (!(a > 0.0f) || std::isinf(a)) return 0.0; // NaN, infinite: 0, as flatten reads them
        return a >= 1.0f ? 1.0 : double(a);
    }
    static double finiteOr0(float v) { return std::isfinite(v) ? double(v) : 0.0; }

    // Counts a kept sample's values that the reads above repair (once a sample, not a piece).
    void countValues(std::size_t k, Repairs& rep) const {
        for (int c = 0; c < image_.channelCount(); ++c) {
            const Channel& ch = image_.channels()[std::size_t(c)];
            if (ch.type == ChannelType::Uint) continue;
            const float v = image_.channelData(c)[k];
            if (!std::isfinite(v))
                ++rep.nonFinite;
            else if (ch.role == ChannelRole::Alpha && (v < 0.0f || v > 1.0f))
                ++rep.alphaClamped;
        }
    }

    [[noreturn]] void tooManyPieces(std::size_t p, std::uint32_t count) const {
        const std::size_t w = std::size_t(image_.width());
        detail::throwOverWorkLimit("tidy: ", image_.dataWindow().min.x + int(p % w),
                                   image_.dataWindow().min.y + int(p / w), count,
                                   detail::piecesOverLimit(maxPieces_));
    }

    const DeepImage& image_;
    std::uint64_t maxPieces_;
    std::vector<int> alphas_;
};

} // namespace

DeepImage tidy(const DeepImage& image, const TidyOptions& options, TidyStats* stats) {
    const int width = image.width();
    const Box2i& dw = image.dataWindow();
    Tidier tidier(image, options.limits.maxPiecesPerPixel);
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::enumerable_thread_specific<Repairs> repairs;
    const BuildOptions build{8, options.threads, options.progress, "tidy"};
    DeepImage result = buildImage(
        detail::emptyLike(image, dw),
        [&](int y0, int y1, SampleBlock& out) {
            Scratch& s = scratch.local();
            Repairs& rep = repairs.local();
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < width; ++x)
                    tidier.pixel(std::size_t(y - dw.min.y) * std::size_t(width) + std::size_t(x), s,
                                 out, rep);
        },
        build);

    TidyStats total;
    for (const Repairs& r : repairs) {
        total.droppedSamples += r.dropped;
        total.swappedDepths += r.swapped;
        total.splits += r.splits;
        total.merges += r.merges;
        total.endlessVolumes += r.endless;
        total.nonFiniteValues += r.nonFinite;
        total.alphaClamped += r.alphaClamped;
    }
    result.setHasMasks(image.hasMasks());
    result.setState(measureState(result, {options.threads, {}}).state);
    if (stats)
        *stats = total;
    else if (total.repaired())
        logWarning("tidy: dropped " + std::to_string(total.droppedSamples) +
                   " sample(s) with a NaN or -inf depth, swapped " +
                   std::to_string(total.swappedDepths) + " with ZBack < Z, made " +
                   std::to_string(total.endlessVolumes) + " endless volume(s) points, read " +
                   std::to_string(total.nonFiniteValues) + " NaN/infinite value(s) as 0, clamped " +
                   std::to_string(total.alphaClamped) + " alpha(s) to [0, 1]");
    return result;
}

} // namespace deep
