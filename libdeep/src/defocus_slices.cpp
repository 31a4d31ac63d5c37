#include "defocus_slices.h"
#include "defocus_layout.h"
#include "op_support.h"

#include <deep/sample_split.h>

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>

namespace deep::detail {

VolumeSlices::VolumeSlices(const DefocusCamera& camera, double slice, double maxRadiusPx, double r)
    : slicePx(slice), ratio(r > 0 ? r : 0), lensScale(camera.lensRadius() * camera.pixelsPerUnit()),
      focus(camera.focusDistance) {
    if (!(slicePx > 0)) return;
    const double uniform = std::ceil(maxRadiusPx / slicePx);
    if (ratio > 0 && std::ceil(1.0 / ratio) < uniform) {
        linear = int(std::ceil(1.0 / ratio));
        const double rest = std::log(maxRadiusPx / (linear * slicePx)) / std::log1p(ratio);
        limit = int(std::min(linear + std::ceil(rest - 1e-9), 1e6));
    } else {
        limit = int(std::min(uniform, 1e6));
    }
}

int VolumeSlices::sliceOfScale(double k) const {
    if (!(slicePx > 0)) return 0;
    const double a = std::abs(k) / slicePx;
    double j = std::floor(k / slicePx);
    if (a > linear) { // the geometric steps, odd in k
        const double g = linear + std::log(a / linear) / std::log1p(ratio);
        j = k < 0 ? -std::ceil(g) : std::floor(g);
        if (!(std::isfinite(j))) j = k < 0 ? -double(limit) : double(limit);
    }
    return int(std::clamp(j, double(-limit), double(limit)));
}

double VolumeSlices::scaleOf(int j) const {
    const int a = j < 0 ? -j : j;
    if (a <= linear) return double(j) * slicePx;
    const double k = linear * slicePx * std::pow(1.0 + ratio, double(a - linear));
    return j < 0 ? -k : k;
}

float VolumeSlices::boundary(int j) const {
    const double inv = 1.0 / focus - scaleOf(j) / lensScale;
    return inv > 0 ? float(1.0 / inv) : INFINITY;
}

bool sliceable(const DeepImage& image, std::size_t s) {
    const float zf = image.zFront()[s], zb = image.zBack()[s];
    return !isHardSurface(image.flags()[s]) && zf > 0.0f && zb > zf && std::isfinite(zb);
}

namespace {

struct Piece {
    int slice;
    float zf, zb;
    Mask mask;
    Flags flags;
    std::size_t src;    // input sample (flags, UINT values)
    std::size_t values; // offset into Work::v
};

struct Work {
    std::vector<Piece> pieces;
    std::vector<float> fronts; // the pixel's hard surfaces' fronts, in order
    std::vector<double> v;
    std::vector<float> raw;
    std::vector<double> acc;           // the composite of the run being written
    std::vector<std::uint8_t> inMixed; // a piece of a group of mixed masks (markMixed)
    std::vector<std::uint32_t> order, depthOrder;
    std::vector<Mask> classes;
};

using Row = InterleavedRow;

class Slicer {
public:
    Slicer(const DeepImage& image, const VolumeSlices& slices, std::uint64_t maxPieces)
        : image_(image), slices_(slices), layout_(image), maxPieces_(maxPieces) {}

    void pixel(std::size_t p, Work& w, Row& row, std::vector<float>& scales,
               std::uint64_t& pieces) const;

private:
    bool sameUints(std::size_t a, std::size_t b) const {
        for (int c : layout_.uintChannel)
            if (image_.uintData(c)[a] != image_.uintData(c)[b]) return false;
        return true;
    }
    bool uintLess(std::size_t a, std::size_t b) const {
        for (int c : layout_.uintChannel)
            if (image_.uintData(c)[a] != image_.uintData(c)[b])
                return image_.uintData(c)[a] < image_.uintData(c)[b];
        return false;
    }
    double scale(double z) const { return slices_.lensScale * (1.0 / slices_.focus - 1.0 / z); }
    double meanScale(float zf, float zb, double alpha) const;
    // Pieces of one group: the same flags, UINT values and slice.
    bool sameGroup(const Piece& a, const Piece& b) const {
        return a.flags == b.flags && a.slice == b.slice && sameUints(a.src, b.src);
    }
    /// Sorts w.order by group, then effective mask, then depth, and marks in w.inMixed the pieces
    /// of every group holding two pieces, one behind the other, whose masks overlap but differ.
    /// Returns whether any is marked.
    bool markMixed(Work& w) const;
    /// Writes the marked groups: their subpixels partitioned into classes covered by the same
    /// pieces, and each class's pieces composited front to back with that class as mask, by the
    /// rules of the runs by mask (`joins`).
    template <class Begin, class Joins, class Join, class Emit>
    void mixedGroups(Work& w, Begin& begin, Joins& joins, Join& join, Emit& emit) const;

    const DeepImage& image_;
    /// Throws when the samples of pixel p would be cut into more than maxPieces_ pieces.
    void checkPieces(std::size_t p, const SampleRange& r) const;

    const VolumeSlices& slices_;
    DefocusLayout layout_;
    std::uint64_t maxPieces_;
};

/// The mean CoC scale of the light of a volume sample over [zf, zb] of alpha `alpha`: by the log
/// law its share before depth fraction x is (1 - (1 - alpha)^x) / alpha, so the fraction t of its
/// light lies before x(t) = log(1 - t alpha) / log(1 - alpha); k(z(t)) is integrated over t by
/// 8-point Gauss-Legendre (k is smooth and varies by at most a slice inside a piece).
double Slicer::meanScale(float zf, float zb, double alpha) const {
    static constexpr double node[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                       0.9602898564975363};
    static constexpr double weight[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                         0.1012285362903763};
    const double u = zf, len = double(zb) - double(zf);
    // Alpha 1 has no log law (every part of it is opaque, splitFraction): the middle depth, as
    // for any other sample.
    if (!(alpha < 1.0)) return scale(u + 0.5 * len);
    const double logT = alpha > 1e-9 ? std::log1p(-alpha) : 0.0;
    double sum = 0;
    for (int i = 0; i < 4; ++i)
        for (double sign : {-1.0, 1.0}) {
            const double t = 0.5 * (1.0 + sign * node[i]);
            const double x = alpha > 1e-9 ? std::log1p(-t * alpha) / logT : t;
            sum += weight[i] * scale(u + x * len);
        }
    return 0.5 * sum;
}

void Slicer::checkPieces(std::size_t p, const SampleRange& r) const {
    if (!maxPieces_ || r.count <= maxPieces_ / std::uint64_t(2 * slices_.limit + 1)) return;
    std::uint64_t n = 0;
    for (std::size_t s = r.begin; s < r.end(); ++s)
        n += sliceable(image_, s)
                 ? std::uint64_t(slices_.sliceOfScale(scale(image_.zBack()[s])) -
                                 slices_.sliceOfScale(scale(image_.zFront()[s])) + 1)
                 : 1;
    if (n <= maxPieces_) return;
    const int w = image_.width();
    throwOverWorkLimit("defocus: ", image_.dataWindow().min.x + int(p % std::size_t(w)),
                       image_.dataWindow().min.y + int(p / std::size_t(w)), r.count,
                       piecesOverLimit(maxPieces_));
}

bool Slicer::markMixed(Work& w) const {
    const std::size_t n = w.pieces.size();
    w.inMixed.assign(n, 0);
    bool differ = false;
    for (std::size_t i = 1; i < n && !differ; ++i)
        differ = effectiveMask(w.pieces[i].mask) != effectiveMask(w.pieces[0].mask);
    if (!differ) return false;
    w.order.resize(n);
    for (std::size_t i = 0; i < n; ++i) w.order[i] = std::uint32_t(i);
    std::sort(w.order.begin(), w.order.end(), [&](std::uint32_t i, std::uint32_t j) {
        const Piece &a = w.pieces[i], &b = w.pieces[j];
        if (a.flags != b.flags) return a.flags < b.flags;
        if (!sameUints(a.src, b.src)) return uintLess(a.src, b.src);
        if (a.slice != b.slice) return a.slice < b.slice;
        const Mask ma = effectiveMask(a.mask), mb = effectiveMask(b.mask);
        if (ma != mb) return ma < mb;
        if (a.zf != b.zf) return a.zf < b.zf;
        if (a.zb != b.zb) return a.zb < b.zb;
        return a.src < b.src;
    });
    bool any = false;
    for (std::size_t g0 = 0; g0 < n;) {
        std::size_t g1 = g0 + 1;
        while (g1 < n && sameGroup(w.pieces[w.order[g1]], w.pieces[w.order[g0]])) ++g1;
        // The group's masks come in order, equal ones together.
        Mask all = 0, last = 0;
        bool overlap = false;
        for (std::size_t k = g0; k < g1; ++k) {
            const Mask m = effectiveMask(w.pieces[w.order[k]].mask);
            if (k > g0 && m == last) continue;
            overlap = overlap || (m & all) != 0;
            all |= m;
            last = m;
        }
        // Mixed: two pieces whose masks overlap but differ, one behind the other. Pieces that
        // overlap in depth stay as they are, as in the runs by mask (flatten resolves them). The
        // pairs looked at are bounded (a hostile pixel of thousands of overlapping pieces keeps
        // the runs by mask beyond it).
        bool mixed = false;
        std::size_t budget = std::size_t(1) << 16;
        for (std::size_t k = g0; overlap && k < g1 && !mixed && budget; ++k)
            for (std::size_t l = k + 1; l < g1 && !mixed && budget; ++l, --budget) {
                const Piece &a = w.pieces[w.order[k]], &b = w.pieces[w.order[l]];
                const Mask ma = effectiveMask(a.mask), mb = effectiveMask(b.mask);
                mixed = ma != mb && (ma & mb) && !(a.zf < b.zb && b.zf < a.zb);
            }
        if (mixed) {
            any = true;
            for (std::size_t k = g0; k < g1; ++k) w.inMixed[w.order[k]] = 1;
        }
        g0 = g1;
    }
    return any;
}

template <class Begin, class Joins, class Join, class Emit>
void Slicer::mixedGroups(Work& w, Begin& begin, Joins& joins, Join& join, Emit& emit) const {
    const std::size_t n = w.order.size();
    for (std::size_t g0 = 0; g0 < n;) {
        std::size_t g1 = g0 + 1;
        while (g1 < n && sameGroup(w.pieces[w.order[g1]], w.pieces[w.order[g0]])) ++g1;
        if (!w.inMixed[w.order[g0]]) {
            g0 = g1;
            continue;
        }
        // Classes: the subpixels covered by the same pieces (each distinct mask splits them).
        w.classes.clear();
        Mask all = 0;
        for (std::size_t k = g0; k < g1; ++k) all |= effectiveMask(w.pieces[w.order[k]].mask);
        w.classes.push_back(all);
        for (std::size_t k = g0; k < g1; ++k) {
            const Mask m = effectiveMask(w.pieces[w.order[k]].mask);
            if (k > g0 && m == effectiveMask(w.pieces[w.order[k - 1]].mask)) continue;
            const std::size_t nc = w.classes.size();
            for (std::size_t c = 0; c < nc; ++c) {
                const Mask in = w.classes[c] & m, out = w.classes[c] & ~m;
                if (in && out) {
                    w.classes[c] = in;
                    w.classes.push_back(out);
                }
            }
        }
        w.depthOrder.assign(w.order.begin() + std::ptrdiff_t(g0),
                            w.order.begin() + std::ptrdiff_t(g1));
        std::sort(w.depthOrder.begin(), w.depthOrder.end(), [&](std::uint32_t i, std::uint32_t j) {
            const Piece &a = w.pieces[i], &b = w.pieces[j];
            if (a.zf != b.zf) return a.zf < b.zf;
            if (a.zb != b.zb) return a.zb < b.zb;
            return a.src < b.src;
        });
        for (const Mask c : w.classes) {
            bool open = false;
            for (const std::uint32_t k : w.depthOrder) {
                const Piece& p = w.pieces[k];
                if (!(effectiveMask(p.mask) & c)) continue;
                if (open && joins(p)) {
                    join(p);
                    continue;
                }
                if (open) emit(c);
                begin(p);
                open = true;
            }
            if (open) emit(c);
        }
        g0 = g1;
    }
}

void Slicer::pixel(std::size_t p, Work& w, Row& row, std::vector<float>& scales,
                   std::uint64_t& pieces) const {
    const SampleRange r = image_.samples(p);
    checkPieces(p, r);
    const int nv = layout_.nv();
    const std::size_t before = row.zf.size();
    w.pieces.clear();
    w.v.clear();
    w.raw.resize(std::size_t(nv));
    w.fronts.clear();
    for (std::size_t s = r.begin; s < r.end(); ++s)
        if (isHardSurface(image_.flags()[s]) && image_.zFront()[s] > 0.0f)
            w.fronts.push_back(image_.zFront()[s]);
    std::sort(w.fronts.begin(), w.fronts.end());
    // Whether a hard surface of the pixel begins strictly inside (a, b).
    auto surfaceInside = [&](float a, float b) {
        const auto f = std::upper_bound(w.fronts.begin(), w.fronts.end(), a);
        return f != w.fronts.end() && *f < b;
    };
    for (std::size_t s = r.begin; s < r.end(); ++s) {
        if (!sliceable(image_, s)) { // copied as it is
            row.zf.push_back(image_.zFront()[s]);
            row.zb.push_back(image_.zBack()[s]);
            row.masks.push_back(image_.masks()[s]);
            row.flags.push_back(image_.flags()[s]);
            for (int c : layout_.valueChannel) row.values.push_back(image_.channelData(c)[s]);
            for (int c : layout_.uintChannel) row.uints.push_back(image_.uintData(c)[s]);
            scales.push_back(NAN);
            continue;
        }
        for (int c = 0; c < nv; ++c) layout_.value(image_, s, c, w.raw[std::size_t(c)]);
        const double zf = image_.zFront()[s], zb = image_.zBack()[s];
        int j0 = slices_.sliceOfScale(scale(zf)), j1 = slices_.sliceOfScale(scale(zb));
        // The slices of the float boundaries the cuts use: a sample ending exactly on a boundary
        // ends in the slice before it (its last piece would otherwise take the next slice's
        // index and join that slice's piece behind it).
        while (j0 > -slices_.limit && slices_.boundary(j0) > float(zf)) --j0;
        while (j1 < slices_.limit && slices_.boundary(j1 + 1) < float(zb)) ++j1;
        while (j1 > j0 && !(slices_.boundary(j1) < float(zb))) --j1;
        float u = float(zf);
        for (int j = j0; j <= j1; ++j) {
            float v = float(zb);
            if (j < j1) {
                const float b = slices_.boundary(j + 1);
                if (!(b > u) || !(b < float(zb))) continue; // no cut inside the sample here
                v = b;
            }
            Piece piece{j, u, v, image_.masks()[s], image_.flags()[s], s, w.v.size()};
            // The part (u, v] by the log law, per alpha; colours follow their alpha, values with
            // no alpha the depth fraction.
            SplitAlpha none;
            none.colorFactor = (double(v) - double(u)) / (zb - zf);
            for (int c = 0; c < nv; ++c) {
                const int a = layout_.isAlpha[std::size_t(c)] ? c : layout_.alphaOf[std::size_t(c)];
                const SplitAlpha part =
                    a >= 0 ? splitSample(w.raw[std::size_t(a)], false, zf, zb, u, v) : none;
                w.v.push_back(layout_.isAlpha[std::size_t(c)]
                                  ? part.alpha
                                  : double(w.raw[std::size_t(c)]) * part.colorFactor);
            }
            w.pieces.push_back(piece);
            u = v;
        }
    }
    // Pieces of one slice, flags, mask and UINT values one behind the other: front over back.
    std::sort(w.pieces.begin(), w.pieces.end(), [&](const Piece& a, const Piece& b) {
        if (a.flags != b.flags) return a.flags < b.flags;
        if (a.mask != b.mask) return a.mask < b.mask;
        if (!sameUints(a.src, b.src)) return uintLess(a.src, b.src);
        if (a.slice != b.slice) return a.slice < b.slice;
        if (a.zf != b.zf) return a.zf < b.zf;
        if (a.zb != b.zb) return a.zb < b.zb;
        return a.src < b.src;
    });
    // The composite of a run of pieces, front to back, into `acc`, and its blur: the mean CoC
    // scale of its light, each member's by the log law (meanScale), the members' weighted by the
    // colour each adds to the piece, else by the alpha each adds. A slice spans up to half a pixel
    // of CoC, and the light inside it need not sit at its middle depth; for a uniform haze the
    // result does not depend on where the renderer cut it.
    std::vector<double>& acc = w.acc;
    Piece cur{};
    double colourSum = 0, colourScale = 0, alphaSum = 0, alphaScale = 0;
    auto weigh = [&](const Piece& piece, const double* add, const double* under) {
        int kAlpha = -1; // the alpha whose mean scale k holds (the colours share one)
        double k = 0;
        for (int c = 0; c < nv; ++c) {
            const int a = layout_.isAlpha[std::size_t(c)] ? c : layout_.alphaOf[std::size_t(c)];
            if (a < 0) continue;
            const double share = std::abs((under ? 1.0 - under[a] : 1.0) * add[c]);
            if (!(share > 0)) continue;
            if (a != kAlpha) {
                k = meanScale(piece.zf, piece.zb, add[a]);
                kAlpha = a;
            }
            (layout_.isAlpha[std::size_t(c)] ? alphaSum : colourSum) += share;
            (layout_.isAlpha[std::size_t(c)] ? alphaScale : colourScale) += share * k;
        }
    };
    auto begin = [&](const Piece& first) {
        cur = first;
        acc.assign(w.v.begin() + std::ptrdiff_t(first.values),
                   w.v.begin() + std::ptrdiff_t(first.values) + nv);
        colourSum = colourScale = alphaSum = alphaScale = 0;
        weigh(cur, acc.data(), nullptr);
    };
    // Whether `next` may join the run: behind it, and no surface of the pixel begins inside
    // (merged across a surface, the piece's light would spread by the log law over the whole
    // range and a share of the light in front of the surface would go behind it).
    auto joins = [&](const Piece& next) {
        return !(next.zf < cur.zb) && !surfaceInside(cur.zf, next.zb);
    };
    auto join = [&](const Piece& next) {
        const double* add = &w.v[next.values];
        weigh(next, add, acc.data());
        // Colours first, under the front alphas; then the alphas.
        for (int c = 0; c < nv; ++c)
            if (!layout_.isAlpha[std::size_t(c)]) {
                const int a = layout_.alphaOf[std::size_t(c)];
                acc[std::size_t(c)] += (a >= 0 ? 1.0 - acc[std::size_t(a)] : 1.0) * add[c];
            }
        for (int c = 0; c < nv; ++c)
            if (layout_.isAlpha[std::size_t(c)])
                acc[std::size_t(c)] += (1.0 - acc[std::size_t(c)]) * add[c];
        cur.zb = next.zb;
    };
    auto emit = [&](Mask mask) {
        // Neither colour nor alpha: NaN, the CoC of the middle depth, as for any other sample.
        scales.push_back(colourSum > 0  ? float(colourScale / colourSum)
                         : alphaSum > 0 ? float(alphaScale / alphaSum)
                                        : NAN);
        row.zf.push_back(cur.zf);
        row.zb.push_back(cur.zb);
        row.masks.push_back(mask);
        row.flags.push_back(cur.flags);
        for (int c = 0; c < nv; ++c) {
            const ChannelType t =
                image_.channels()[std::size_t(layout_.valueChannel[std::size_t(c)])].type;
            row.values.push_back(storedValue(t, float(acc[std::size_t(c)])));
        }
        for (int c : layout_.uintChannel) row.uints.push_back(image_.uintData(c)[cur.src]);
        ++pieces;
    };
    // Pieces of one slice, flags and UINT values whose masks overlap but differ (a full-mask
    // sample between two of a partial mask, where the renderer kept a pixel's rays apart because
    // their light differs) composite per subpixel: markMixed flags them and mixedGroups writes
    // them. The others composite by mask, as before.
    const bool mixed = markMixed(w);
    for (std::size_t i = 0; i < w.pieces.size();) {
        if (mixed && w.inMixed[i]) {
            ++i;
            continue;
        }
        begin(w.pieces[i]);
        std::size_t j = i + 1;
        for (; j < w.pieces.size(); ++j) {
            const Piece& next = w.pieces[j];
            if (next.flags != cur.flags || next.mask != cur.mask || next.slice != cur.slice ||
                !sameUints(next.src, cur.src) || !joins(next))
                break;
            join(next);
        }
        emit(cur.mask);
        i = j;
    }
    if (mixed) mixedGroups(w, begin, joins, join, emit);
    row.counts.push_back(std::uint32_t(row.zf.size() - before));
}

} // namespace

bool sliceVolumes(const DeepImage& image, const VolumeSlices& slices, int threads,
                  std::uint64_t maxPiecesPerPixel, DeepImage& out, std::vector<float>& scales,
                  std::uint64_t& pieces, std::size_t countFrom, std::size_t countTo) {
    pieces = 0;
    if (!(slices.slicePx > 0)) return false;
    bool any = false;
    for (std::size_t s = 0; s < image.sampleCount() && !any; ++s) any = sliceable(image, s);
    if (!any) return false;
    const Slicer slicer(image, slices, maxPiecesPerPixel);
    const int h = image.height(), w = image.width();
    std::vector<Row> rows(static_cast<std::size_t>(h));
    std::vector<std::vector<float>> rowScales(static_cast<std::size_t>(h));
    std::atomic<std::uint64_t> total{0};
    tbb::enumerable_thread_specific<Work> works;
    parallelFor(std::size_t(h), threads, 4, [&](const tbb::blocked_range<std::size_t>& r) {
        Work& work = works.local();
        std::uint64_t n = 0;
        for (std::size_t y = r.begin(); y != r.end(); ++y) {
            std::uint64_t m = 0;
            for (int x = 0; x < w; ++x)
                slicer.pixel(y * std::size_t(w) + std::size_t(x), work, rows[y], rowScales[y], m);
            if (y >= countFrom && y < countTo) n += m;
        }
        total += n;
    });
    pieces = total;
    out = assembleRows(image, rows, threads);
    scales.clear();
    scales.reserve(out.sampleCount());
    for (const std::vector<float>& r : rowScales) scales.insert(scales.end(), r.begin(), r.end());
    return true;
}

} // namespace deep::detail
