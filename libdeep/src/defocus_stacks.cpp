#include "defocus_stacks.h"
#include "defocus_layout.h"
#include "op_support.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>

namespace deep::detail {
namespace {

constexpr std::size_t kMaxRun = 32; // samples a run: subpixel signatures fit in 32 bits

using Row = InterleavedRow;

struct Work {
    std::vector<std::uint32_t> order;
    std::vector<double> k;
    std::vector<float> v; // sanitised values of the pixel's samples, nv each
    std::vector<double> out, T;
};

class Locker {
public:
    Locker(const DeepImage& image, const DefocusCamera& camera, double tol,
           const std::string& idChannel)
        : image_(image), camera_(camera), layout_(image), tol_(tol),
          id_(idChannel.empty() ? -1 : image.findChannel(idChannel)) {}

    void pixel(std::size_t p, Work& w, Row& row, std::vector<std::uint8_t>& cut,
               std::uint64_t& merged) const;

private:
    void copy(std::size_t s, Row& row) const {
        row.zf.push_back(image_.zFront()[s]);
        row.zb.push_back(image_.zBack()[s]);
        row.masks.push_back(image_.masks()[s]);
        row.flags.push_back(image_.flags()[s]);
        for (int c : layout_.valueChannel) row.values.push_back(image_.channelData(c)[s]);
        for (int c : layout_.uintChannel) row.uints.push_back(image_.uintData(c)[s]);
    }
    void run(std::size_t begin, const std::uint32_t* idx, std::size_t n, Work& w, Row& row) const;
    /// The bits of sample s's id (0 without an id channel).
    std::uint32_t idOf(std::size_t s) const {
        if (id_ < 0) return 0;
        if (image_.channels()[std::size_t(id_)].type == ChannelType::Uint)
            return image_.uintData(id_)[s];
        std::uint32_t bits;
        const float v = image_.channelData(id_)[s];
        std::memcpy(&bits, &v, sizeof bits);
        return bits;
    }

    const DeepImage& image_;
    const DefocusCamera& camera_;
    DefocusLayout layout_;
    double tol_;
    int id_; // channel separating surfaces, -1 if none
};

void Locker::pixel(std::size_t p, Work& w, Row& row, std::vector<std::uint8_t>& cut,
                   std::uint64_t& merged) const {
    const SampleRange r = image_.samples(p);
    const std::size_t before = row.zf.size();
    if (r.count < 2) {
        for (std::size_t s = r.begin; s < r.end(); ++s) copy(s, row);
        row.counts.push_back(r.count);
        cut.resize(row.zf.size(), 0);
        return;
    }
    const int nv = layout_.nv();
    w.order.resize(r.count);
    std::iota(w.order.begin(), w.order.end(), 0u);
    const float* zf = image_.zFront() + r.begin;
    const float* zb = image_.zBack() + r.begin;
    auto front = [&](std::uint32_t i) { // NaN depths last (they never join a run)
        const float z = std::min(zf[i], zb[i]);
        return std::isnan(zf[i]) || std::isnan(zb[i]) ? INFINITY : z;
    };
    std::stable_sort(w.order.begin(), w.order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return front(a) < front(b); });
    w.k.resize(r.count);
    w.v.resize(std::size_t(r.count) * std::size_t(nv));
    for (std::uint32_t i = 0; i < r.count; ++i) {
        const double mid =
            std::isinf(zb[i]) ? double(zb[i]) : 0.5 * (double(zf[i]) + double(zb[i]));
        w.k[i] = std::isnan(zf[i]) || std::isnan(zb[i]) || !(zf[i] > 0)
                     ? NAN
                     : camera_.cocScalePixels(mid);
        for (int c = 0; c < nv; ++c)
            layout_.value(image_, r.begin + i, c, w.v[i * std::size_t(nv) + std::size_t(c)]);
    }
    // Runs: strictly behind one another, same flags, no matte, CoC within the tolerance. The
    // stacked sample spans the run's depths, so no other sample of the pixel may reach into that
    // span: a run starts only where every sample before it has ended, and members reaching past
    // the front of the sample that follows the run are left out of it. Opaque samples are the
    // exception to the first rule: a run of opaque samples keeps, per subpixel, the front one's
    // depths and values alone, so it spans nothing they did not (a surface meeting another
    // inside a volume sample that overlaps both, as the floor meets a wall in haze).
    auto opaque = [&](std::uint32_t i) {
        bool any = false;
        for (int c = 0; c < nv; ++c)
            if (layout_.isAlpha[std::size_t(c)]) {
                if (!(w.v[i * std::size_t(nv) + std::size_t(c)] >= 1.0f)) return false;
                any = true;
            }
        return any;
    };
    std::size_t start = 0;
    // Sample i may join the run [start, i) when it is strictly behind every member it shares a
    // subpixel with. It may overlap in depth a member of a disjoint mask (no subpixel holds both:
    // the floor's piece beside a surface standing on it, at the line where they meet), unless
    // that member is hidden wholly by opaque members before it (the floor behind the surface):
    // such a member stays out of the run, scattered whole (docs/defocus.md, "The wall's foot on
    // the floor").
    auto behindWhereItMeets = [&](std::size_t i) {
        const std::uint32_t s = w.order[i];
        const Mask m = effectiveMask(image_.masks()[r.begin + s]);
        const float f = std::min(zf[s], zb[s]);
        Mask hiding = 0; // subpixels of opaque members before j
        for (std::size_t j = start; j < i; ++j) {
            const std::uint32_t t = w.order[j];
            const Mask mt = effectiveMask(image_.masks()[r.begin + t]);
            if (!(f > std::max(zf[t], zb[t])) && ((mt & m) || (mt & ~hiding) == 0)) return false;
            if (opaque(t)) hiding |= mt;
        }
        return true;
    };
    float seenBack = -INFINITY, priorBack = -INFINITY; // farthest back before i, before the run
    auto flush = [&](std::size_t end, float nextFront) {
        const std::size_t from = row.zf.size();
        std::size_t last = end;
        while (last - start > 1 &&
               std::max(zf[w.order[last - 1]], zb[w.order[last - 1]]) > nextFront)
            --last;
        if (last - start == 1)
            copy(r.begin + w.order[start], row);
        else {
            run(r.begin, &w.order[start], last - start, w, row);
            merged += last - start;
        }
        // A run of more than one surface: its samples are cut from each surface's coverage.
        bool several = false;
        for (std::size_t j = start + 1; j < last && !several; ++j)
            several = idOf(r.begin + w.order[j]) != idOf(r.begin + w.order[start]);
        cut.resize(from, 0);
        cut.resize(row.zf.size(), several ? 1 : 0);
        for (std::size_t k = last; k < end; ++k) copy(r.begin + w.order[k], row);
        cut.resize(row.zf.size(), 0);
    };
    for (std::size_t i = 0; i < r.count; ++i) {
        const std::uint32_t s = w.order[i];
        const Flags f = image_.flags()[r.begin + s];
        bool join = i > start && i - start < kMaxRun;
        if (join) {
            const std::uint32_t first = w.order[start];
            join = f == image_.flags()[r.begin + first] && !isMatte(f) && !isAdditive(f) &&
                   std::abs(w.k[s] - w.k[first]) <= tol_ && behindWhereItMeets(i) &&
                   (!(priorBack > front(first)) || (opaque(first) && opaque(s)));
        }
        if (!join) {
            if (i > start) flush(i, front(s));
            start = i;
            priorBack = seenBack;
        }
        seenBack = std::max(seenBack, std::max(zf[s], zb[s]));
    }
    flush(r.count, INFINITY);
    row.counts.push_back(std::uint32_t(row.zf.size() - before));
}

/// Composites the run idx[0..n) (front to back) per group of subpixels covered by the same of
/// its samples; groups with identical results share one sample.
void Locker::run(std::size_t begin, const std::uint32_t* idx, std::size_t n, Work& w,
                 Row& row) const {
    const int nv = layout_.nv();
    std::array<std::uint32_t, 64> sig{};
    bool legacy = true;
    for (std::size_t j = 0; j < n; ++j) {
        const Mask m = image_.masks()[begin + idx[j]];
        legacy = legacy && m == kMaskEmpty;
        const Mask e = effectiveMask(m);
        for (int b = 0; b < 64; ++b)
            if ((e >> b) & 1u) sig[std::size_t(b)] |= 1u << j;
    }
    struct Group {
        std::uint32_t sig;
        Mask mask;
        float zf, zb;
        std::size_t values; // offset in w.out
        std::size_t src;
    };
    std::vector<Group> groups;
    for (int b = 0; b < 64; ++b) {
        const std::uint32_t g = sig[std::size_t(b)];
        if (!g) continue;
        auto same =
            std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.sig == g; });
        if (same != groups.end())
            same->mask |= Mask(1) << b;
        else
            groups.push_back({g, Mask(1) << b, 0, 0, 0, 0});
    }
    w.out.assign(groups.size() * std::size_t(nv), 0.0);
    for (std::size_t gi = 0; gi < groups.size(); ++gi) {
        Group& grp = groups[gi];
        grp.values = gi * std::size_t(nv);
        w.T.assign(std::size_t(nv), 1.0);
        double* out = &w.out[grp.values];
        bool firstSeen = false;
        for (std::size_t j = 0; j < n; ++j) {
            if (!((grp.sig >> j) & 1u)) continue;
            const std::size_t s = begin + idx[j];
            const float* v = &w.v[std::size_t(idx[j]) * std::size_t(nv)];
            double visible = 0.0; // largest transmittance in front of this sample
            bool anyAlpha = false;
            for (int c = 0; c < nv; ++c)
                if (layout_.isAlpha[std::size_t(c)]) {
                    anyAlpha = true;
                    visible = std::max(visible, w.T[std::size_t(c)]);
                }
            if (!anyAlpha) visible = 1.0;
            const float zf = std::min(image_.zFront()[s], image_.zBack()[s]);
            const float zb = std::max(image_.zFront()[s], image_.zBack()[s]);
            if (!firstSeen) {
                grp.zf = zf;
                grp.zb = zb;
                grp.src = s;
                firstSeen = true;
            } else if (visible > 0.0) {
                grp.zb = zb;
            }
            for (int c = 0; c < nv; ++c) {
                const int a = layout_.isAlpha[std::size_t(c)] ? c : layout_.alphaOf[std::size_t(c)];
                out[c] += (a >= 0 ? w.T[std::size_t(a)] : 1.0) * v[c];
            }
            for (int c = 0; c < nv; ++c)
                if (layout_.isAlpha[std::size_t(c)]) w.T[std::size_t(c)] *= 1.0 - v[c];
        }
        // An earlier group with the same result (the back sample hidden everywhere): one sample.
        for (std::size_t e = 0; e < gi; ++e) {
            Group& x = groups[e];
            if (x.mask && x.zf == grp.zf && x.zb == grp.zb && x.src == grp.src &&
                std::equal(out, out + nv, &w.out[x.values])) {
                x.mask |= grp.mask;
                grp.mask = 0;
                break;
            }
        }
    }
    for (const Group& g : groups) {
        if (!g.mask) continue;
        row.zf.push_back(g.zf);
        row.zb.push_back(g.zb);
        row.masks.push_back(legacy && g.mask == kMaskFull ? kMaskEmpty : g.mask);
        row.flags.push_back(image_.flags()[g.src]);
        for (int c = 0; c < nv; ++c) {
            const ChannelType t =
                image_.channels()[std::size_t(layout_.valueChannel[std::size_t(c)])].type;
            row.values.push_back(storedValue(t, float(w.out[g.values + std::size_t(c)])));
        }
        for (int c : layout_.uintChannel) row.uints.push_back(image_.uintData(c)[g.src]);
    }
}

} // namespace

std::uint64_t lockStacks(const DeepImage& image, const DefocusCamera& camera, double tolerancePx,
                         const std::string& idChannel, int threads, DeepImage& out,
                         std::vector<std::uint8_t>& cut, std::size_t countFrom,
                         std::size_t countTo) {
    const Locker locker(image, camera, tolerancePx, idChannel);
    const int h = image.height(), w = image.width();
    std::vector<Row> rows(static_cast<std::size_t>(h));
    std::vector<std::vector<std::uint8_t>> cuts(static_cast<std::size_t>(h));
    std::atomic<std::uint64_t> merged{0};
    tbb::enumerable_thread_specific<Work> works;
    parallelFor(std::size_t(h), threads, 4, [&](const tbb::blocked_range<std::size_t>& r) {
        Work& work = works.local();
        std::uint64_t m = 0;
        for (std::size_t y = r.begin(); y != r.end(); ++y) {
            std::uint64_t n = 0;
            for (int x = 0; x < w; ++x)
                locker.pixel(y * std::size_t(w) + std::size_t(x), work, rows[y], cuts[y], n);
            if (y >= countFrom && y < countTo) m += n;
        }
        merged += m;
    });
    out = assembleRows(image, rows, threads);
    cut.clear();
    cut.reserve(out.sampleCount());
    for (const auto& c : cuts) cut.insert(cut.end(), c.begin(), c.end());
    return merged;
}

} // namespace deep::detail
