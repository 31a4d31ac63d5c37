// defocus(): output driven, so that every output pixel depends on the input only (deterministic
// for any thread count, no write conflicts). For each output pixel, the input samples within
// reach whose footprint touches it become entries; entries are sorted and cut into layers; each
// layer's footprints are rasterised into the pixel's 64 subpixels and summed; each layer is then
// written as one sample per group of agreeing subpixels. Rows go to row buffers, then one copy.
#include "deep/radix_sort.h"
#include "defocus_cells.h"
#include "defocus_footprint.h"
#include "defocus_layout.h"
#include "defocus_slices.h"
#include "defocus_stacks.h"
#include "defocus_stream.h"
#include "op_support.h"

#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/image_builder.h>

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>

namespace deep {
namespace {

using detail::ApertureShape;
using detail::Footprint;

enum : std::uint8_t { kDrop, kExact, kSpread };
enum : std::uint8_t { kCoverExact, kCoverPartial, kCoverFull };
constexpr int kSlots = 4; // parallel layers of one run (see buildPixel)
// Samples whose CoC is below this many subpixels stay exactly as they are (mask and all); the
// footprints above blend continuously from a single subpixel.
constexpr double kExactScale = 1e-3;

/// One way a sample is spread: on a lattice of L x L cells a pixel, as the blend of the
/// footprints at the two whole numbers of cells around its radius (so that the footprint, and
/// the image, change continuously with depth instead of jumping at each lattice radius).
struct Component {
    double scaleA = 0, scaleB = 0; // signed scales: floor(|s|) and floor(|s|) + 1 cells
    double wA = 0, wB = 0; // value a cell gets per covering source subpixel from each footprint
                           // (times the partial weight): (1 - t) L^2 / (64 nA) and t L^2 / (64 nB)
    int reachPx = 0;       // pixels an output pixel can be from this one and be reached
    std::uint8_t lattice = 8;
};

/// What the setup pass works out for every input sample.
struct SourceInfo {
    float zf = 0, zb = 0; // sanitised depth range
    std::uint8_t kind = kDrop;
    std::uint8_t parts = 0; // spread samples: 1 component, 2 where two lattices blend
    double exactWeight = 1; // kExact: the partial weight
    int slice = INT_MIN;    // thick volume samples: their slice of the blur grid
    bool loose = false;     // a thick volume sample not cut into slices (see buildPixel)
    std::array<Component, 2> part;
};

/// The value layout plus the channel separating surfaces.
struct Layout : detail::DefocusLayout {
    int id = -1; // image channel separating surfaces
    bool idIsUint = false;
    Layout(const DeepImage& image, const std::string& idChannel) : DefocusLayout(image) {
        if (idChannel.empty()) return;
        id = image.findChannel(idChannel);
        if (id >= 0) idIsUint = image.channels()[std::size_t(id)].type == ChannelType::Uint;
    }
};

/// One input sample whose footprint touches the output pixel being built.
struct Entry {
    float zf, zb;
    Flags key; // flags without the additive and partial-count bits
    std::uint32_t id;
    int slice;            // layers never join two slices of a volume
    std::uint32_t window; // source pixel's index in the (2R+1)^2 window around the output pixel
    std::uint8_t cover;
    std::uint8_t cut;      // from a stack of several surfaces (lockStacks)
    std::uint8_t part;     // which component of the sample
    bool loose;            // SourceInfo::loose (in the padding before dxp: 48 bytes an entry)
    std::int16_t dxp, dyp; // output pixel minus source pixel
    std::size_t src;
    Mask mask; // effective mask (0 became full)
};

/// The order of a pixel's entries: flags key, id, slice, front, back, source sample, component,
/// window pixel (one sample seen again beyond the border), packed into four words compared in
/// turn (cheaper to sort than the entries themselves).
struct EntryKey {
    std::uint64_t k[4];
    std::uint32_t index;
};

EntryKey keyOf(const Entry& e, std::uint32_t index) {
    EntryKey k;
    k.k[0] = std::uint64_t(e.key) << 32 | e.id;
    k.k[1] =
        std::uint64_t(std::uint32_t(e.slice) ^ 0x80000000u) << 32 | detail::numericOrderBits(e.zf);
    k.k[2] = std::uint64_t(detail::numericOrderBits(e.zb)) << 32 | std::uint64_t(e.src) >> 32;
    // window < 2^31: (2 R + 1)^2 with R at most a few thousand pixels.
    k.k[3] = std::uint64_t(e.src) << 32 | std::uint64_t(e.part) << 31 | e.window;
    k.index = index;
    return k;
}

bool keyLess(const EntryKey& a, const EntryKey& b) {
    if (a.k[0] != b.k[0]) return a.k[0] < b.k[0];
    if (a.k[1] != b.k[1]) return a.k[1] < b.k[1];
    if (a.k[2] != b.k[2]) return a.k[2] < b.k[2];
    return a.k[3] < b.k[3];
}

/// One output sample of a pixel before it goes to the row buffer.
struct PixelSample {
    float zf, zb;
    Flags flags;
    std::uint32_t id;
    Mask mask;
    std::size_t src;    // where UINT channels come from
    std::size_t values; // offset into PixelWork::values
};

struct Output {
    std::vector<std::uint32_t> counts; // per pixel of the row
    std::vector<float> zf, zb;
    std::vector<Mask> masks;
    std::vector<Flags> flags;
    std::vector<float> values; // nv a sample
    std::vector<std::uint32_t> uints;
};

constexpr int bitOf(int cx, int ry) {
    return (7 - ry) * 8 + cx;
} // ry counted from the top

struct PixelWork {
    std::vector<Entry> entries, sorted;
    std::vector<EntryKey> sortKeys; // entries' sort keys
    // Per window pixel and parallel layer of the open run: masks and farthest depth of its entries
    // (valid when stamp[pixel] == epoch).
    std::vector<std::uint64_t> stampMask;
    std::vector<float> stampBack;
    std::vector<std::uint32_t> stamp;
    std::uint32_t epoch = 0;
    std::vector<int> layerOf;
    std::vector<std::size_t> layerStart, fill;
    // emitLayers, when some layers hold pieces of stacks of several surfaces: their depth spans,
    // their order by depth, the ids of the open group and the alpha per subpixel of its layers.
    struct LayerSpan {
        float zf, zb;
        bool cut;
    };
    std::vector<LayerSpan> spans;
    std::vector<int> layerOrder;
    std::vector<std::uint32_t> groupIds;
    std::array<double, 64> under{}; // alpha per subpixel of a group's layers so far
    std::vector<Entry> grouped;
    // Layer sums: over the whole pixel (nv values, then coverage); per subpixel (acc) and per cell
    // of the coarse lattice (coarse), channel-major with the coverage last: acc[c * 64 + cell].
    std::vector<double> uni, acc, coarse;
    bool fineUsed = false, coarseUsed = false;
    std::vector<double> cell; // per subpixel values, subpixel-major, for grouping
    std::vector<std::int64_t> keys;
    std::array<int, 64> order{};
    std::vector<double> groupSum;
    std::vector<float> values; // output sample values
    std::vector<PixelSample> out;
    detail::CellMemo memo; // footprint covers and full-mask cell counts seen so far
};

class Defocuser {
public:
    /// `cut`: one byte a sample of `image` (lockStacks), or empty. `scales`: one a sample of
    /// `image` (sliceVolumes: the mean CoC scale of a piece's light, NaN for the rest), or empty.
    Defocuser(const DeepImage& image, const DefocusCamera& camera, const DefocusOptions& o,
              const detail::VolumeSlices& slices, const std::vector<std::uint8_t>& cut,
              const std::vector<float>& scales)
        : image_(image), camera_(camera), o_(o), shape_(camera.aperture),
          layout_(image, o.idChannel), slices_(slices), cut_(cut), scales_(scales),
          w_(image.width()), h_(image.height()) {
        for (int c = 0; c < layout_.nv() && alpha_ < 0; ++c)
            if (layout_.isAlpha[std::size_t(c)]) alpha_ = c;
    }

    /// Output rows [y0, y1] only (absolute), the input-side statistics counted over the samples
    /// of rows [countY0, countY1] (the streamed defocus: the image holds the rows within reach).
    void restrictRows(int y0, int y1, int countY0, int countY1) {
        outY0_ = y0;
        outY1_ = y1;
        rowsY0_ = countY0;
        rowsY1_ = countY1;
    }
    void setup(DefocusStats& stats);
    DeepImage run(DefocusStats& stats);

private:
    void buildPixel(int x, int y, PixelWork& work, Output& out) const;
    void collect(int x, int y, PixelWork& work) const;
    /// Returns the coverage weight the entry added (subpixels times its footprint weights).
    double accumulate(const Entry& e, PixelWork& work) const;
    void emitLayers(int layers, PixelWork& work) const;
    void emitLayer(const Entry* begin, const Entry* end, PixelWork& work,
                   std::array<double, 64>* under = nullptr, bool adds = true) const;
    void addUnder(double* v, Mask mask, std::array<double, 64>& under, bool adds) const;
    std::uint32_t idOf(std::size_t s) const {
        if (layout_.id < 0) return 0;
        if (layout_.idIsUint) return image_.uintData(layout_.id)[s];
        std::uint32_t bits;
        const float v = image_.channelData(layout_.id)[s];
        std::memcpy(&bits, &v, sizeof bits);
        return bits;
    }

    const DeepImage& image_;
    const DefocusCamera& camera_;
    const DefocusOptions& o_;
    ApertureShape shape_;
    Layout layout_;
    const detail::VolumeSlices& slices_;
    const std::vector<std::uint8_t>& cut_;
    const std::vector<float>& scales_;
    int alpha_ = -1; // the first alpha value
    int w_, h_;
    bool gather_ = false;
    int window_ = 0;                          // R: pixels searched each side of an output pixel
    std::array<int, 4> maxScale_{};           // largest |footprint scale| on lattices 1, 2, 4, 8
    int outY0_ = INT_MIN, outY1_ = INT_MAX;   // output rows, absolute
    int rowsY0_ = INT_MIN, rowsY1_ = INT_MAX; // rows whose samples the statistics count
    // WorkLimits::maxStepsPerPixel: 64 steps an entry of an output pixel; 0: no limit.
    std::uint64_t stepLimit_ = 0;
    std::vector<SourceInfo> info_;
    std::vector<int> pixelReach_; // max reach over the pixel's spread samples, -1 if none
    std::vector<float> values_;   // sanitised values, nv a sample
    std::vector<int> popcount_;   // covered subpixels a sample (64 for mask 0)
};

void Defocuser::setup(DefocusStats& stats) {
    gather_ = o_.method == DefocusMethod::Gather;
    const std::size_t n = image_.sampleCount();
    const int nv = layout_.nv();
    info_.assign(n, {});
    values_.assign(n * std::size_t(nv), 0.0f);
    popcount_.assign(n, 0);
    pixelReach_.assign(image_.pixelCount(), -1);
    const float maxR = o_.maxRadiusPx;
    std::atomic<std::uint64_t> inFocus{0}, clamped{0}, invalid{0}, sanitised{0};
    std::atomic<double> maxCoc{0.0};
    detail::parallelFor(
        image_.pixelCount(), o_.threads, 256, [&](const tbb::blocked_range<std::size_t>& r) {
            std::uint64_t nFocus = 0, nClamp = 0, nInvalid = 0, nSan = 0;
            double localMax = 0.0;
            for (std::size_t p = r.begin(); p != r.end(); ++p) {
                const SampleRange range = image_.samples(p);
                int reach = -1;
                // Counted: the statistics of the samples of output rows only.
                const int row = image_.dataWindow().min.y + int(p / std::size_t(w_));
                const bool counted = row >= rowsY0_ && row <= rowsY1_;
                const std::uint64_t was[5] = {nFocus, nClamp, nInvalid, nSan, 0};
                const double wasMax = localMax;
                for (std::size_t s = range.begin; s < range.end(); ++s) {
                    SourceInfo& in = info_[s];
                    for (int v = 0; v < nv; ++v)
                        nSan += layout_.value(image_, s, v,
                                              values_[s * std::size_t(nv) + std::size_t(v)]);
                    const Mask m = effectiveMask(image_.masks()[s]);
                    popcount_[s] = bitCount(m);
                    float zf = image_.zFront()[s], zb = image_.zBack()[s];
                    if (std::isnan(zf) || std::isnan(zb)) {
                        ++nInvalid;
                        in.kind = kDrop;
                        continue;
                    }
                    if (zb < zf) std::swap(zf, zb);
                    in.zf = zf;
                    in.zb = zb;
                    const Flags f = image_.flags()[s];
                    const double partial =
                        isAdditive(f) && partialCount(f) ? partialWeight(f) : 1.0;
                    in.kind = kExact;
                    in.exactWeight = partial;
                    if (!(zf > 0.0f)) {
                        ++nInvalid;
                        continue;
                    }
                    const double mid =
                        std::isinf(zb) ? double(zb) : 0.5 * (double(zf) + double(zb));
                    double k = camera_.cocScalePixels(mid);
                    if (!isHardSurface(image_.flags()[s]) && zb > zf && std::isfinite(zb)) {
                        if (slices_.slicePx > 0)
                            in.slice = slices_.sliceOfScale(k);
                        else
                            in.loose = true;
                    }
                    // A volume piece is blurred where its light is (the slice stays its middle's).
                    if (!scales_.empty() && !std::isnan(scales_[s])) k = scales_[s];
                    localMax = std::max(localMax, std::abs(k));
                    if (std::abs(k) > maxR) {
                        k = k < 0 ? -double(maxR) : double(maxR);
                        ++nClamp;
                    }
                    if (std::abs(8.0 * k) < kExactScale) {
                        ++nFocus;
                        continue;
                    }
                    in.kind = kSpread;
                    // Blur under a pixel keeps every subpixel, over two pixels the quality's
                    // lattice, in between a blend of the two; the gather preview works in pixels.
                    const double rad = std::abs(k);
                    const int q = gather_ ? 1 : o_.quality;
                    std::pair<int, double> use[2] = {{q, 1.0}, {q, 0.0}};
                    if (!gather_ && q != 8 && rad < 2.0) {
                        use[0] = {8, rad < 1.0 ? 1.0 : 2.0 - rad};
                        use[1] = {q, rad < 1.0 ? 0.0 : rad - 1.0};
                    }
                    in.parts = 0;
                    for (const auto& [L, share] : use) {
                        if (share <= 0.0) continue;
                        Component& c = in.part[in.parts++];
                        const double sc = L * k, a = std::floor(std::abs(sc)), t = std::abs(sc) - a;
                        const double sign = sc < 0 ? -1.0 : 1.0;
                        c.lattice = std::uint8_t(L);
                        c.scaleA = sign * a;
                        c.scaleB = sign * (a + 1);
                        const Footprint A(shape_, c.scaleA), B(shape_, c.scaleB);
                        c.wA = partial * share * (1 - t) * L * L / (64.0 * double(A.count()));
                        c.wB = partial * share * t * L * L / (64.0 * double(B.count()));
                        c.reachPx = ((c.wB > 0 ? B : A).reach() + L - 1) / L;
                        reach = std::max(reach, c.reachPx);
                    }
                }
                pixelReach_[p] = reach;
                if (!counted) {
                    nFocus = was[0];
                    nClamp = was[1];
                    nInvalid = was[2];
                    nSan = was[3];
                    localMax = wasMax;
                }
            }
            inFocus += nFocus;
            clamped += nClamp;
            invalid += nInvalid;
            sanitised += nSan;
            double seen = maxCoc.load();
            while (localMax > seen && !maxCoc.compare_exchange_weak(seen, localMax)) {
            }
        });
    int maxReach = 0;
    for (int r : pixelReach_) maxReach = std::max(maxReach, r);
    window_ = maxReach;
    // The lattice scales are whole numbers of cells, up to one past L times the clamped CoC.
    for (int i = 0; i < 4; ++i)
        maxScale_[std::size_t(i)] = int(std::ceil((1 << i) * double(maxR))) + 1;
    stepLimit_ = o_.limits.maxStepsPerPixel;
    stats.inputSamples = n;
    stats.inFocusSamples = inFocus;
    stats.clampedSamples = clamped;
    stats.invalidDepthSamples = invalid;
    stats.sanitisedValues = sanitised;
    stats.maxCocPx = maxCoc;
}

void Defocuser::collect(int x, int y, PixelWork& work) const {
    work.entries.clear();
    const int R = window_, side = 2 * R + 1;
    // With extendBorders, pixels beyond the data window repeat the nearest edge pixel.
    const bool extend = o_.extendBorders;
    const int y0 = extend ? y - R : std::max(0, y - R),
              y1 = extend ? y + R : std::min(h_ - 1, y + R);
    const int x0 = extend ? x - R : std::max(0, x - R),
              x1 = extend ? x + R : std::min(w_ - 1, x + R);
    for (int sy = y0; sy <= y1; ++sy) {
        const int dyp = y - sy;
        const int py = std::min(h_ - 1, std::max(0, sy));
        for (int sx = x0; sx <= x1; ++sx) {
            const int dxp = x - sx;
            const int px = std::min(w_ - 1, std::max(0, sx));
            const std::size_t p = std::size_t(py) * std::size_t(w_) + std::size_t(px);
            const bool own = dxp == 0 && dyp == 0;
            if (!own) {
                const int reach = pixelReach_[p];
                if (std::abs(dxp) > reach || std::abs(dyp) > reach) continue;
            }
            const SampleRange range = image_.samples(p);
            for (std::size_t s = range.begin; s < range.end(); ++s) {
                const SourceInfo& in = info_[s];
                auto add = [&](std::uint8_t cover, std::uint8_t part) {
                    Entry e;
                    e.zf = in.zf;
                    e.zb = in.zb;
                    e.key = image_.flags()[s] & ~(kFlagAdditive | kFlagPartialCountMask);
                    e.id = idOf(s);
                    e.slice = in.slice;
                    e.loose = in.loose;
                    e.window = std::uint32_t((sy - y + R) * side + (sx - x + R));
                    e.cover = cover;
                    e.cut = alpha_ >= 0 && !cut_.empty() ? cut_[s] : 0;
                    e.part = part;
                    e.dxp = std::int16_t(dxp);
                    e.dyp = std::int16_t(dyp);
                    e.src = s;
                    e.mask = effectiveMask(image_.masks()[s]);
                    work.entries.push_back(e);
                    if (stepLimit_ && 64 * std::uint64_t(work.entries.size()) > stepLimit_)
                        detail::throwOverWorkLimit("defocus: ", image_.dataWindow().min.x + x,
                                                   image_.dataWindow().min.y + y,
                                                   work.entries.size(),
                                                   detail::stepsOverLimit(stepLimit_));
                };
                std::uint8_t cover;
                if (in.kind == kDrop) continue;
                if (in.kind == kExact) {
                    if (!own) continue;
                    cover = kCoverExact;
                } else {
                    for (int c = 0; c < in.parts; ++c) {
                        const Component& part = in.part[std::size_t(c)];
                        if (std::abs(dxp) > part.reachPx || std::abs(dyp) > part.reachPx) continue;
                        // Cell offsets between the two pixels span L (dxp, dyp) +- (L - 1): empty
                        // when the outer footprint misses them, full when the inner holds them.
                        const int L = part.lattice;
                        const int ox0 = L * dxp - (L - 1), ox1 = L * dxp + (L - 1);
                        const int oy0 = L * dyp - (L - 1), oy1 = L * dyp + (L - 1);
                        auto coverOf = [&](double scale) {
                            if (work.memo.held(L, scale, dxp, dyp))
                                return work.memo.cover(L, scale, dxp, dyp);
                            return Footprint(shape_, scale).classify(ox0, ox1, oy0, oy1);
                        };
                        if (coverOf(part.wB > 0 ? part.scaleB : part.scaleA) == Footprint::Empty)
                            continue;
                        // (B holds A: full for A is full for both.)
                        const bool full = coverOf(part.scaleA) == Footprint::Full;
                        add(full ? kCoverFull : kCoverPartial, std::uint8_t(c));
                    }
                    continue;
                }
                add(cover, 0);
            }
        }
    }
}

/// Adds one entry to the open layer's sums: whole pixel (full cover), per subpixel (exact
/// entries and lattice 8), or per cell of the coarse lattice.
double Defocuser::accumulate(const Entry& e, PixelWork& work) const {
    const int nv = layout_.nv();
    const SourceInfo& in = info_[e.src];
    const Component& part = in.part[e.part];
    const float* v = &values_[e.src * std::size_t(nv)];
    if (e.cover == kCoverFull) {
        const double wgt = popcount_[e.src] * (part.wA + part.wB);
        for (int c = 0; c < nv; ++c) work.uni[std::size_t(c)] += wgt * v[c];
        work.uni[std::size_t(nv)] += wgt; // coverage
        return wgt;
    }
    const int L = e.cover == kCoverExact ? 8 : part.lattice;
    const int cells = L * L;
    bool& used = L == 8 ? work.fineUsed : work.coarseUsed;
    std::vector<double>& acc = L == 8 ? work.acc : work.coarse;
    if (!used) {
        std::fill(acc.begin(), acc.begin() + std::ptrdiff_t(cells) * (nv + 1), 0.0);
        used = true;
    }
    alignas(32) double weight[64];
    std::array<std::uint8_t, 64> counts{};
    if (e.cover == kCoverExact) {
        for (int ry = 0; ry < 8; ++ry)
            for (int cx = 0; cx < 8; ++cx)
                weight[ry * 8 + cx] = ((e.mask >> bitOf(cx, ry)) & 1u) ? in.exactWeight : 0.0;
    } else {
        std::fill(weight, weight + cells, 0.0);
        for (int level = 0; level < 2; ++level) {
            const double w = level ? part.wB : part.wA;
            if (w == 0.0) continue;
            const double scale = level ? part.scaleB : part.scaleA;
            const bool held = work.memo.held(L, scale, e.dxp, e.dyp);
            const Mask* covers = nullptr;
            if (e.mask == kMaskFull && held) {
                const std::array<std::uint8_t, 64>& n = work.memo.counts(L, scale, e.dxp, e.dyp);
                for (int k = 0; k < cells; ++k) weight[k] += n[std::size_t(k)] * w;
            } else if (held && (covers = work.memo.covers(L, scale, e.dxp, e.dyp))) {
                int n[64];
                detail::coveredCounts(e.mask, covers, cells, n);
                for (int k = 0; k < cells; ++k) weight[k] += n[k] * w;
            } else {
                detail::cellCounts(Footprint(shape_, scale), L, e.dxp, e.dyp, e.mask, counts);
                for (int k = 0; k < cells; ++k) weight[k] += counts[std::size_t(k)] * w;
            }
        }
    }
    double* cov = &acc[std::size_t(nv) * std::size_t(cells)];
    double total = 0.0;
    for (int k = 0; k < cells; ++k) {
        cov[k] += weight[k];
        total += weight[k];
    }
    for (int c = 0; c < nv; ++c) {
        double* a = &acc[std::size_t(c) * std::size_t(cells)];
        const double x = v[c];
        for (int k = 0; k < cells; ++k) a[k] += weight[k] * x;
    }
    return total;
}

/// The subpixels of cell u (row from the top times L plus column) of lattice L.
Mask cellMask(int L, int u) {
    static const auto table = [] {
        std::array<std::array<Mask, 64>, 9> t{};
        for (int l : {1, 2, 4, 8}) {
            const int side = 8 / l;
            for (int c = 0; c < l * l; ++c)
                for (int ry = (c / l) * side; ry < (c / l) * side + side; ++ry)
                    for (int cx = (c % l) * side; cx < (c % l) * side + side; ++cx)
                        t[std::size_t(l)][std::size_t(c)] |= Mask(1) << bitOf(cx, ry);
        }
        return t;
    }();
    return table[std::size_t(L)][std::size_t(u)];
}

/// Values v of the subpixels `mask` of a layer behind the layers of other surfaces of one group
/// (emitLayers), whose alpha per subpixel is `under`: scaled so that its alpha b adds to theirs,
/// a, up to 1 in all (a + b), instead of compositing under them (a + b (1 - a)); `under` then
/// holds the sum. Without `adds` the values stay as they are and `under` gets their composite.
void Defocuser::addUnder(double* v, Mask mask, std::array<double, 64>& under, bool adds) const {
    double a = 0;
    int n = 0;
    for (int k = 0; k < 64; ++k)
        if ((mask >> k) & 1u) {
            a += under[std::size_t(k)];
            ++n;
        }
    a /= n;
    const double b = v[alpha_];
    double added = b;
    if (adds && b > 0.0 && a < 1.0) {
        added = (std::min(1.0, a + b) - a) / (1.0 - a);
        const double f = added / b;
        for (int c = 0; c < layout_.nv(); ++c) v[c] *= f;
    }
    for (int k = 0; k < 64; ++k)
        if ((mask >> k) & 1u) under[std::size_t(k)] += added * (1.0 - under[std::size_t(k)]);
}

/// Sums the layer [begin, end) and appends its samples to work.out; with `under`, adds its alpha
/// to the layers in front (addUnder).
void Defocuser::emitLayer(const Entry* begin, const Entry* end, PixelWork& work,
                          std::array<double, 64>* under, bool adds) const {
    const int nv = layout_.nv();
    std::fill(work.uni.begin(), work.uni.end(), 0.0);
    work.fineUsed = work.coarseUsed = false;
    // The layer's depth range: its entries' fronts and backs averaged with the weight of what
    // each adds (coverage times alpha; coverage alone where nothing adds alpha), so that a faint
    // edge of a neighbour's footprint does not stretch the range of what this pixel holds.
    // Infinite depths (and an all-zero weight) take the union instead.
    float zf = begin->zf, zb = begin->zb;
    double wSum = 0.0, wZf = 0.0, wZb = 0.0, cSum = 0.0, cZf = 0.0, cZb = 0.0;
    bool finite = true;
    const bool anyAlpha =
        std::find(layout_.isAlpha.begin(), layout_.isAlpha.end(), true) != layout_.isAlpha.end();
    for (const Entry* e = begin; e != end; ++e) {
        zf = std::min(zf, e->zf);
        zb = std::max(zb, e->zb);
        finite = finite && std::isfinite(e->zf) && std::isfinite(e->zb);
        const double cover = accumulate(*e, work);
        double alpha = anyAlpha ? 0.0 : 1.0;
        const float* v = &values_[e->src * std::size_t(nv)];
        for (int c = 0; c < nv; ++c)
            if (layout_.isAlpha[std::size_t(c)]) alpha = std::max(alpha, double(v[c]));
        wSum += cover * alpha;
        wZf += cover * alpha * double(e->zf);
        wZb += cover * alpha * double(e->zb);
        cSum += cover;
        cZf += cover * double(e->zf);
        cZb += cover * double(e->zb);
    }
    if (finite && end - begin > 1) {
        const bool byAlpha = wSum > 0.0;
        const double n = byAlpha ? wSum : cSum;
        if (n > 0.0) {
            // Clamped to the union: rounding must not move the range outside its entries.
            zf = std::clamp(float((byAlpha ? wZf : cZf) / n), zf, zb);
            zb = std::clamp(float((byAlpha ? wZb : cZb) / n), zf, zb);
        }
    }
    // Alpha above 1 (pieces of one layer overlapping) is normalised with its colour.
    auto cap = [&](double* v) {
        for (int c = 0; c < nv; ++c) {
            if (!layout_.isAlpha[std::size_t(c)] || v[c] <= 1.0) continue;
            const double f = 1.0 / v[c];
            v[c] = 1.0;
            for (int d = 0; d < nv; ++d)
                if (layout_.alphaOf[std::size_t(d)] == c) v[d] *= f;
        }
    };
    auto add = [&](Mask mask, const double* v, double divide) {
        PixelSample s;
        s.zf = zf;
        s.zb = zb;
        s.flags = begin->key;
        s.id = begin->id;
        s.mask = mask;
        s.src = begin->src;
        s.values = work.values.size();
        for (int c = 0; c < nv; ++c) work.values.push_back(float(v[c] / divide));
        work.out.push_back(s);
    };
    const double uniCov = work.uni[std::size_t(nv)];
    if (!work.fineUsed && !work.coarseUsed) {
        if (uniCov <= 0.0) return;
        cap(work.uni.data());
        if (under) addUnder(work.uni.data(), kMaskFull, *under, adds);
        add(kMaskFull, work.uni.data(), 1.0);
        return;
    }
    // Units: subpixels when any entry went to the subpixel sums, else cells of the coarse lattice.
    const int cL = gather_ ? 1 : o_.quality, cCells = cL * cL;
    const int L = work.fineUsed ? 8 : cL, units = L * L, down = 8 / cL;
    const double tol = o_.valueTolerance;
    int covered = 0;
    for (int u = 0; u < units; ++u) {
        const int cell = L == 8 ? ((u / 8) / down) * cL + (u % 8) / down : u;
        double cov = uniCov;
        if (work.fineUsed) cov += work.acc[std::size_t(nv) * 64 + std::size_t(u)];
        if (work.coarseUsed) cov += work.coarse[std::size_t(nv * cCells + cell)];
        if (cov <= 0.0) continue;
        double* v = &work.cell[std::size_t(u) * std::size_t(nv)];
        for (int c = 0; c < nv; ++c) {
            v[c] = work.uni[std::size_t(c)];
            if (work.fineUsed) v[c] += work.acc[std::size_t(c) * 64 + std::size_t(u)];
            if (work.coarseUsed) v[c] += work.coarse[std::size_t(c * cCells + cell)];
        }
        cap(v);
        if (under) addUnder(v, cellMask(L, u), *under, adds);
        // Units in the same cell of a grid of the tolerance's size (in every value) share one
        // sample, their mean. Tolerance 0: equal values only.
        std::int64_t* k = &work.keys[std::size_t(u) * std::size_t(nv)];
        for (int c = 0; c < nv; ++c) {
            if (tol > 0.0)
                k[c] = std::int64_t(std::floor(v[c] / tol));
            else
                std::memcpy(&k[c], &v[c], sizeof(double));
        }
        work.order[std::size_t(covered++)] = u;
    }
    auto keyLess = [&](int a, int b) {
        const std::int64_t* ka = &work.keys[std::size_t(a) * std::size_t(nv)];
        const std::int64_t* kb = &work.keys[std::size_t(b) * std::size_t(nv)];
        for (int c = 0; c < nv; ++c)
            if (ka[c] != kb[c]) return ka[c] < kb[c];
        return a < b;
    };
    std::sort(work.order.begin(), work.order.begin() + covered, keyLess);
    std::vector<double>& sum = work.groupSum;
    for (int i = 0; i < covered;) {
        const int first = work.order[std::size_t(i)];
        const std::int64_t* kf = &work.keys[std::size_t(first) * std::size_t(nv)];
        std::fill(sum.begin(), sum.end(), 0.0);
        Mask mask = 0;
        int n = 0;
        for (; i < covered; ++i) {
            const int u = work.order[std::size_t(i)];
            if (!std::equal(kf, kf + nv, &work.keys[std::size_t(u) * std::size_t(nv)])) break;
            const double* v = &work.cell[std::size_t(u) * std::size_t(nv)];
            for (int c = 0; c < nv; ++c) sum[std::size_t(c)] += v[c];
            mask |= cellMask(L, u);
            ++n;
        }
        add(mask, sum.data(), double(n));
    }
}

/// Emits the pixel's layers [0, layers) (grouped in work.grouped by work.layerStart).
void Defocuser::emitLayers(int layers, PixelWork& work) const {
    auto layer = [&](int l, std::array<double, 64>* under, bool adds = true) {
        emitLayer(work.grouped.data() + work.layerStart[std::size_t(l)],
                  work.grouped.data() + work.layerStart[std::size_t(l) + 1], work, under, adds);
    };
    bool anyCut = false;
    for (std::size_t i = 0; i < work.layerStart[std::size_t(layers)] && !anyCut; ++i)
        anyCut = work.grouped[i].cut;
    if (!anyCut) {
        for (int l = 0; l < layers; ++l) layer(l, nullptr);
        return;
    }
    // Pieces of a stack of several surfaces hold only what the pinhole saw of each, so the layers
    // of those surfaces, where they meet in depth, share one pixel's coverage: their alphas add up
    // (addUnder) instead of compositing over one another, which would leave holes where they
    // overlap (docs/defocus.md, "Stacks of surfaces that meet"). A group: layers of one flags key
    // and distinct ids, in depth order, each beginning within the depth tolerance of the group's
    // farthest depth so far. Layers holding such pieces add up with the group; the others (a
    // surface seen whole, as the floor beside the wall standing on it) are written as they are
    // and count in the group's alpha, and begin a group only while the open one holds none.
    using LayerSpan = PixelWork::LayerSpan;
    std::vector<LayerSpan>& spans = work.spans;
    spans.resize(std::size_t(layers));
    for (int l = 0; l < layers; ++l) {
        const Entry* b = work.grouped.data() + work.layerStart[std::size_t(l)];
        const Entry* e = work.grouped.data() + work.layerStart[std::size_t(l) + 1];
        LayerSpan sp{b->zf, b->zb, false};
        for (const Entry* x = b; x != e; ++x) {
            sp.zf = std::min(sp.zf, x->zf);
            sp.zb = std::max(sp.zb, x->zb);
            sp.cut = sp.cut || x->cut;
        }
        spans[std::size_t(l)] = sp;
    }
    work.layerOrder.resize(std::size_t(layers));
    for (int l = 0; l < layers; ++l) work.layerOrder[std::size_t(l)] = l;
    std::sort(work.layerOrder.begin(), work.layerOrder.end(), [&](int a, int b) {
        const LayerSpan &p = spans[std::size_t(a)], &q = spans[std::size_t(b)];
        if (p.zf != q.zf) return p.zf < q.zf;
        if (p.zb != q.zb) return p.zb < q.zb;
        return a < b;
    });
    const float tol = o_.depthTolerance;
    bool open = false, groupCut = false;
    Flags key = 0;
    float far = 0;
    std::vector<std::uint32_t>& ids = work.groupIds;
    for (int l : work.layerOrder) {
        const LayerSpan& sp = spans[std::size_t(l)];
        const Entry& first = work.grouped[work.layerStart[std::size_t(l)]];
        const bool joins = open && first.key == key && sp.zf <= far + tol * std::abs(far) &&
                           std::find(ids.begin(), ids.end(), first.id) == ids.end();
        if (!sp.cut && !joins && open && groupCut) {
            layer(l, nullptr);
            continue;
        }
        if (!joins) {
            open = true;
            groupCut = sp.cut;
            key = first.key;
            far = sp.zb;
            ids.assign(1, first.id);
            work.under.fill(0.0);
        } else {
            far = std::max(far, sp.zb);
            ids.push_back(first.id);
            groupCut = groupCut || sp.cut;
        }
        layer(l, &work.under, sp.cut);
    }
}

void Defocuser::buildPixel(int x, int y, PixelWork& work, Output& out) const {
    collect(x, y, work);
    std::vector<Entry>& entries = work.entries;
    // In EntryKey's order (a total order, so any sort gives the same sequence).
    work.sortKeys.resize(entries.size());
    for (std::size_t i = 0; i < entries.size(); ++i)
        work.sortKeys[i] = keyOf(entries[i], std::uint32_t(i));
    std::sort(work.sortKeys.begin(), work.sortKeys.end(), keyLess);
    work.sorted.resize(entries.size());
    for (std::size_t i = 0; i < entries.size(); ++i)
        work.sorted[i] = entries[work.sortKeys[i].index];
    entries.swap(work.sorted);
    work.out.clear();
    work.values.clear();
    // Layers. Sorted by (flags, id, depth), entries chain into one run while the depth gap stays
    // within the tolerance. Inside a run an entry strictly behind an entry of the same source
    // pixel with an overlapping mask (two surfaces along one pinhole ray) goes to a parallel
    // layer behind, the first of up to kSlots whose pixel it does not meet that way.
    // Thick volume samples not cut into slices (loose) chain only where they overlap in depth:
    // a haze's consecutive samples touch, and their pieces must composite one behind the other,
    // not add up side by side; and one that would need a slot past the last begins a new run
    // instead of being summed into the last slot (docs/defocus.md, "Volumes without slices").
    const float tol = o_.depthTolerance;
    float back = 0.0f;  // the run's farthest depth
    int slots = 0;      // parallel layers open in the run
    int firstLayer = 0; // layer number of the run's slot 0
    int layers = 0;
    work.layerOf.resize(entries.size());
    auto openRun = [&](const Entry& e) {
        if (++work.epoch == 0) { // wrapped: forget every stamp
            std::fill(work.stamp.begin(), work.stamp.end(), 0u);
            work.epoch = 1;
        }
        firstLayer = layers;
        slots = 0;
        back = e.zb;
    };
    auto touch = [&](std::size_t w) {
        if (work.stamp[w] == work.epoch) return;
        work.stamp[w] = work.epoch;
        for (int k = 0; k < kSlots; ++k) {
            work.stampMask[w * kSlots + std::size_t(k)] = 0;
            work.stampBack[w * kSlots + std::size_t(k)] = -std::numeric_limits<float>::infinity();
        }
    };
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const Entry& e = entries[i];
        const bool near = e.loose ? e.zf < back : e.zf <= back + tol * std::abs(back);
        const bool chain = i > 0 && e.key == entries[i - 1].key && e.id == entries[i - 1].id &&
                           e.slice == entries[i - 1].slice && near;
        if (!chain) openRun(e);
        const std::size_t w = e.window;
        touch(w);
        int slot = 0;
        if (chain && e.src == entries[i - 1].src && e.window == entries[i - 1].window) {
            slot = work.layerOf[i - 1] - firstLayer; // components of one footprint sum
        } else {
            // Additive fragments of one surface sum; any other entry meeting one of its own pixel
            // in a subpixel (behind it, or overlapping it in depth) must not be added to it.
            const bool additive = isAdditive(image_.flags()[e.src]);
            while (slot < slots && (work.stampMask[w * kSlots + std::size_t(slot)] & e.mask) &&
                   (!additive || e.zf > work.stampBack[w * kSlots + std::size_t(slot)]))
                ++slot;
        }
        if (slot == slots && slots == kSlots && e.loose) {
            openRun(e);
            touch(w);
            slot = 0;
        }
        if (slot == slots) {
            if (slots < kSlots) {
                ++slots;
                ++layers;
            } else {
                slot = kSlots - 1;
            }
        }
        work.stampMask[w * kSlots + std::size_t(slot)] |= e.mask;
        float& sb = work.stampBack[w * kSlots + std::size_t(slot)];
        sb = std::max(sb, e.zb);
        work.layerOf[i] = firstLayer + slot;
        back = std::max(back, e.zb);
    }
    // Entries grouped by layer (stable: each layer keeps the sorted order).
    work.layerStart.assign(std::size_t(layers) + 1, 0);
    for (int l : work.layerOf) ++work.layerStart[std::size_t(l) + 1];
    for (int l = 0; l < layers; ++l)
        work.layerStart[std::size_t(l) + 1] += work.layerStart[std::size_t(l)];
    work.grouped.resize(entries.size());
    work.fill.assign(work.layerStart.begin(), work.layerStart.end() - 1);
    for (std::size_t i = 0; i < entries.size(); ++i)
        work.grouped[work.fill[std::size_t(work.layerOf[i])]++] = entries[i];
    emitLayers(layers, work);

    std::sort(work.out.begin(), work.out.end(), [](const PixelSample& a, const PixelSample& b) {
        if (a.zf != b.zf) return a.zf < b.zf;
        if (a.zb != b.zb) return a.zb < b.zb;
        if (a.flags != b.flags) return a.flags < b.flags;
        if (a.id != b.id) return a.id < b.id;
        if (a.src != b.src) return a.src < b.src;
        return a.mask < b.mask;
    });
    const int nv = layout_.nv();
    out.counts.push_back(std::uint32_t(work.out.size()));
    for (const PixelSample& s : work.out) {
        out.zf.push_back(s.zf);
        out.zb.push_back(s.zb);
        out.masks.push_back(s.mask);
        out.flags.push_back(s.flags);
        for (int c = 0; c < nv; ++c) {
            const ChannelType t =
                image_.channels()[std::size_t(layout_.valueChannel[std::size_t(c)])].type;
            out.values.push_back(detail::storedValue(t, work.values[s.values + std::size_t(c)]));
        }
        for (int c : layout_.uintChannel) out.uints.push_back(image_.uintData(c)[s.src]);
    }
}

DeepImage Defocuser::run(DefocusStats& stats) {
    const int nv = layout_.nv();
    const std::size_t nu = layout_.uintChannel.size();
    const std::size_t side = std::size_t(2 * window_ + 1);
    struct RowWork {
        PixelWork pixel;
        Output row;
        bool thick = false;
    };
    tbb::enumerable_thread_specific<RowWork> works([&] {
        RowWork r;
        PixelWork& w = r.pixel;
        w.stamp.assign(side * side, 0u);
        w.stampMask.assign(side * side * kSlots, 0);
        w.stampBack.assign(side * side * kSlots, 0.0f);
        w.uni.assign(std::size_t(nv) + 1, 0.0);
        w.acc.assign(64 * (std::size_t(nv) + 1), 0.0);
        w.coarse.assign(64 * (std::size_t(nv) + 1), 0.0);
        w.cell.assign(64 * std::size_t(nv), 0.0);
        w.keys.assign(64 * std::size_t(nv), 0);
        w.groupSum.assign(std::size_t(nv), 0.0);
        // The memo holds at most 8 R + 2 scales of (2 R + 1)^2 offsets on lattice 8: up to
        // R = 16 (10 MB a thread at most).
        if (window_ <= 16) w.memo = detail::CellMemo(shape_, maxScale_, window_);
        return r;
    });
    const BuildOptions build{1, o_.threads, o_.progress, "defocus"};
    const int top = image_.dataWindow().min.y;
    Box2i rows = image_.dataWindow();
    rows.min.y = std::max(rows.min.y, outY0_);
    rows.max.y = std::min(rows.max.y, outY1_);
    DeepImage result = buildImage(
        detail::emptyLike(image_, rows),
        [&](int y0, int y1, SampleBlock& block) {
            RowWork& work = works.local();
            Output& out = work.row;
            for (int y = y0; y < y1; ++y) {
                out.counts.clear();
                out.zf.clear();
                out.zb.clear();
                out.masks.clear();
                out.flags.clear();
                out.values.clear();
                out.uints.clear();
                for (int x = 0; x < w_; ++x) buildPixel(x, y - top, work.pixel, out);
                // Values come interleaved (nv, nu a sample): into the block's columns.
                std::size_t k = 0;
                for (std::uint32_t n : out.counts) {
                    for (std::uint32_t j = 0; j < n; ++j, ++k) {
                        const std::size_t i =
                            block.addSample(out.zf[k], out.zb[k], out.masks[k], out.flags[k]);
                        work.thick = work.thick || out.zb[k] != out.zf[k];
                        for (int c = 0; c < nv; ++c)
                            block
                                .floatValues[std::size_t(layout_.valueChannel[std::size_t(c)])][i] =
                                out.values[k * std::size_t(nv) + std::size_t(c)];
                        for (std::size_t c = 0; c < nu; ++c)
                            block.uintValues[std::size_t(layout_.uintChannel[c])][i] =
                                out.uints[k * nu + c];
                    }
                    block.endPixel();
                }
            }
        },
        build);
    bool thick = image_.hasZBack();
    for (const RowWork& w : works) thick = thick || w.thick;
    result.setHasZBack(thick);
    result.setHasMasks(true);
    result.setState(DeepState::Sorted);
    stats.outputSamples = result.sampleCount();
    return result;
}

/// lockStacks' bytes a sample carried over to sliceVolumes' output, which copies the samples it
/// does not cut first in each pixel, in their order (pieces of thick volumes get 0).
std::vector<std::uint8_t> afterSlicing(const DeepImage& before, const DeepImage& after,
                                       const std::vector<std::uint8_t>& bytes) {
    std::vector<std::uint8_t> out(after.sampleCount(), 0);
    for (std::size_t p = 0; p < before.pixelCount(); ++p) {
        std::size_t j = after.samples(p).begin;
        const SampleRange r = before.samples(p);
        for (std::size_t s = r.begin; s < r.end(); ++s)
            if (!detail::sliceable(before, s)) out[j++] = bytes[s];
    }
    return out;
}

void checkOptions(const DefocusOptions& o) {
    if (o.quality != 1 && o.quality != 2 && o.quality != 4 && o.quality != 8)
        throw Error("defocus: quality must be 1, 2, 4 or 8, got " + std::to_string(o.quality));
    if (!(o.maxRadiusPx >= 0.0f) || o.maxRadiusPx > 4096.0f)
        throw Error("defocus: the maximum radius must be in [0, 4096] pixels");
    if (!(o.depthTolerance >= 0.0f) || !std::isfinite(o.depthTolerance))
        throw Error("defocus: the depth tolerance must be a non-negative number");
    if (!(o.stackTolerancePx >= 0.0f) || !std::isfinite(o.stackTolerancePx))
        throw Error("defocus: the stack tolerance must be a non-negative number");
    if (!(o.valueTolerance >= 0.0f) || !std::isfinite(o.valueTolerance))
        throw Error("defocus: the value tolerance must be a non-negative number");
    if (!(o.volumeSlicePx >= 0.0f) || !std::isfinite(o.volumeSlicePx))
        throw Error("defocus: the volume slice must be a non-negative number of pixels");
    if (!(o.volumeSliceRatio >= 0.0f) || !std::isfinite(o.volumeSliceRatio))
        throw Error("defocus: the volume slice ratio must be a non-negative number");
}

} // namespace

namespace {

DeepImage defocusImpl(const DeepImage& image, const DefocusCamera& camera,
                      const DefocusOptions& options, DefocusStats* stats, int outY0, int outY1,
                      int y0, int y1) {
    const auto start = std::chrono::steady_clock::now();
    checkOptions(options);
    DefocusCamera cam = camera;
    if (cam.imageWidthPx == 0) {
        const Box2i& d = image.displayWindow();
        cam.imageWidthPx = d.isEmpty() ? image.width() : d.max.x - d.min.x + 1;
    }
    cam.validate();
    DefocusStats local;
    DefocusStats& s = stats ? *stats : local;
    s = {};
    // Rows of the image whose samples are counted (relative to its first row).
    const int top = image.dataWindow().min.y;
    const std::size_t countFrom = std::size_t(std::max<std::int64_t>(0, std::int64_t(y0) - top));
    const std::size_t countTo =
        y1 == INT_MAX ? SIZE_MAX
                      : std::size_t(std::max<std::int64_t>(0, std::int64_t(y1) - top + 1));
    // Samples that move together through the lens are composited first (defocus_stacks.h).
    DeepImage locked;
    std::vector<std::uint8_t> fromStacks; // a byte a sample of `locked`
    if (options.stackTolerancePx > 0.0f) {
        s.lockedSamples =
            detail::lockStacks(image, cam, options.stackTolerancePx, options.idChannel,
                               options.threads, locked, fromStacks, countFrom, countTo);
        if (std::find(fromStacks.begin(), fromStacks.end(), 1) == fromStacks.end())
            fromStacks.clear();
    }
    const DeepImage& stacked = options.stackTolerancePx > 0.0f ? locked : image;
    // Thick volume samples cut on the blur grid (defocus_slices.h).
    const detail::VolumeSlices slices(cam, options.volumeSlicePx, options.maxRadiusPx,
                                      options.volumeSliceRatio);
    DeepImage sliced;
    std::vector<float> scales; // a sample of `sliced`
    const bool cut =
        detail::sliceVolumes(stacked, slices, options.threads, options.limits.maxPiecesPerPixel,
                             sliced, scales, s.volumePieces, countFrom, countTo);
    if (cut && !fromStacks.empty()) fromStacks = afterSlicing(stacked, sliced, fromStacks);
    if (!cut) scales.clear();
    Defocuser d(cut ? sliced : stacked, cam, options, slices, fromStacks, scales);
    d.restrictRows(outY0, outY1, y0, y1);
    d.setup(s);
    s.inputSamples = 0;
    for (int y = std::max(y0, top); y <= std::min(y1, image.dataWindow().max.y); ++y)
        for (int x = image.dataWindow().min.x; x <= image.dataWindow().max.x; ++x)
            s.inputSamples += image.samples(x, y).count;
    DeepImage result = d.run(s);
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace

DeepImage defocus(const DeepImage& image, const DefocusCamera& camera,
                  const DefocusOptions& options, DefocusStats* stats) {
    return defocusImpl(image, camera, options, stats, INT_MIN, INT_MAX, INT_MIN, INT_MAX);
}

namespace detail {

DeepImage defocusRows(const DeepImage& image, const DefocusCamera& camera,
                      const DefocusOptions& options, int outY0, int outY1, int countY0, int countY1,
                      DefocusStats& stats) {
    return defocusImpl(image, camera, options, &stats, outY0, outY1, countY0, countY1);
}

int defocusReachRows(const DefocusOptions& options) {
    // A footprint of radius s cells blends the lattice footprints of floor(s) and floor(s) + 1
    // cells; the CoC is clamped to maxRadiusPx, so no sample reaches further than this.
    return int(std::ceil(double(options.maxRadiusPx))) + 2;
}

} // namespace detail

FlatImage defocusFlat(const DeepImage& image, const DefocusCamera& camera,
                      const DefocusOptions& options, FlattenOptions flattenOptions,
                      DefocusStats* stats) {
    if (flattenOptions.threads == 0) flattenOptions.threads = options.threads;
    return flatten(defocus(image, camera, options, stats), flattenOptions);
}

} // namespace deep
