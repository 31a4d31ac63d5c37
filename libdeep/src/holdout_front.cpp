#include "holdout_front.h"

#include "op_support.h"
#include "subpixel_groups.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace deep::detail {

namespace {

// As the exact holdout (and flatten): a NaN depth or a front at -inf drops the sample.
bool usable(float zf, float zb) {
    return !std::isnan(zf) && !std::isnan(zb) &&
           std::min(zf, zb) != -std::numeric_limits<float>::infinity();
}

double clamp01(float a) {
    return std::isfinite(a) ? std::min(1.0, std::max(0.0, double(a))) : 0.0;
}

} // namespace

FrontHoldout::FrontHoldout(const DeepImage& src, const DeepImage& mask, const WorkLimits& limits,
                           HoldoutMethod method)
    : src_(src), mask_(mask), limits_(limits), averaged_(method == HoldoutMethod::Averaged) {
    maskAlpha_ = mask.findChannel("A");
    if (maskAlpha_ >= 0 && mask.channels()[std::size_t(maskAlpha_)].type == ChannelType::Uint)
        maskAlpha_ = -1;
    // Alpha groups as the exact holdout's: each alpha channel with its colours; colour without
    // alpha is emission only.
    for (int c = 0; c < src.channelCount(); ++c) {
        const Channel& ch = src.channels()[std::size_t(c)];
        isAlpha_.push_back(ch.role == ChannelRole::Alpha && ch.type != ChannelType::Uint);
        if (ch.type == ChannelType::Uint) {
            groupOf_.push_back(-1);
            continue;
        }
        const int a = ch.role == ChannelRole::Alpha ? c : ch.alpha;
        auto it = std::find(alphas_.begin(), alphas_.end(), a);
        if (it == alphas_.end()) it = alphas_.insert(alphas_.end(), a);
        groupOf_.push_back(int(it - alphas_.begin()));
    }
}

void FrontHoldout::copy(std::size_t k, Mask mask, SampleBlock& out) const {
    out.zFront.push_back(src_.zFront()[k]);
    out.zBack.push_back(src_.zBack()[k]);
    out.masks.push_back(mask);
    out.flags.push_back(src_.flags()[k]);
    for (int c = 0; c < src_.channelCount(); ++c) {
        if (src_.channels()[std::size_t(c)].type == ChannelType::Uint)
            out.uintValues[std::size_t(c)].push_back(src_.uintData(c)[k]);
        else
            out.floatValues[std::size_t(c)].push_back(src_.channelData(c)[k]);
    }
}

// Values are read as flatten reads them (alpha clamped to [0, 1], a non-finite value as 0),
// then scaled by their alpha group's factor.
void FrontHoldout::scaled(std::size_t k, Mask mask, const double* scale, SampleBlock& out) const {
    out.zFront.push_back(src_.zFront()[k]);
    out.zBack.push_back(src_.zBack()[k]);
    out.masks.push_back(mask);
    out.flags.push_back(src_.flags()[k]);
    for (int c = 0; c < src_.channelCount(); ++c) {
        if (groupOf_[std::size_t(c)] < 0) {
            out.uintValues[std::size_t(c)].push_back(src_.uintData(c)[k]);
            continue;
        }
        const float v = src_.channelData(c)[k];
        const double u = isAlpha_[std::size_t(c)] ? clamp01(v) : std::isfinite(v) ? v : 0.0;
        out.floatValues[std::size_t(c)].push_back(float(u * scale[groupOf_[std::size_t(c)]]));
    }
}

// The pixel's subpixel groups (every sample of either image covers a group entirely or misses
// it) and its usable holdout samples.
void FrontHoldout::split(int x, int y, const SampleRange& r, FrontScratch& s) const {
    s.hf.clear();
    s.hb.clear();
    s.a.clear();
    s.logKeep.clear();
    s.hard.clear();
    s.groups.assign(1, kMaskFull);
    auto refine = [&](Mask m) { detail::splitSubpixelGroups(s.groups, effectiveMask(m)); };
    if (!mask_.contains(x, y)) return;
    const SampleRange h = mask_.samples(x, y);
    for (std::size_t k = h.begin; k < h.end(); ++k) {
        const float zf = mask_.zFront()[k], zb = mask_.zBack()[k];
        if (!usable(zf, zb)) continue;
        const double f = std::min(zf, zb), b = std::max(zf, zb);
        s.hf.push_back(f);
        s.hb.push_back(std::isinf(b) ? f : b); // as the exact holdout: a point at its front
        s.a.push_back(maskAlpha_ >= 0 ? clamp01(mask_.channelData(maskAlpha_)[k]) : 0.0);
        s.logKeep.push_back(std::log1p(-s.a.back()));
        s.hard.push_back(isHardSurface(mask_.flags()[k]));
        refine(mask_.masks()[k]);
    }
    if (s.hf.empty()) return;
    for (std::size_t k = r.begin; k < r.end(); ++k)
        if (usable(src_.zFront()[k], src_.zBack()[k])) refine(src_.masks()[k]);
    s.covers.assign(s.hf.size(), 0);
    std::size_t j = 0;
    for (std::size_t k = h.begin; k < h.end(); ++k) {
        if (!usable(mask_.zFront()[k], mask_.zBack()[k])) continue;
        const Mask m = effectiveMask(mask_.masks()[k]);
        for (std::size_t g = 0; g < s.groups.size(); ++g)
            if (s.groups[g] & m) s.covers[j] |= std::uint64_t(1) << g;
        ++j;
    }
}

// The holdout's transmittance in group `bit` just in front of depth z (`after`: just behind it,
// with its points at z): each sample wholly in front absorbs its alpha, one straddling z the part
// in front (a volume's optical depth grows linearly through its range, a hard surface's alpha).
double FrontHoldout::transmittance(const FrontScratch& s, std::uint64_t bit, double z,
                                   bool after) const {
    double t = 1.0, depth = 0.0; // depth: the straddling volumes' optical depth in front of z
    for (std::size_t j = 0; j < s.hf.size(); ++j) {
        const double f = s.hf[j], b = s.hb[j];
        if (!(s.covers[j] & bit) || f > z || (f == z && !(after && b == f))) continue;
        if (b <= z)
            t *= 1.0 - s.a[j];
        else if (s.hard[j])
            t *= 1.0 - s.a[j] * (z - f) / (b - f);
        else if (s.a[j] >= 1.0)
            return 0.0;
        else
            depth += s.logKeep[j] * (z - f) / (b - f);
    }
    return depth != 0.0 ? t * std::exp(depth) : t;
}

// The holdout's transmittance over [zf, zb] weighted by where the src sample (alpha a) absorbs:
// uniformly along a hard surface's linear ramp, by the power law along a volume. Between two
// boundaries of the holdout the transmittance is taken as exponential between its values there
// (exact for volumes), so each interval integrates in closed form (s.bz, s.tl, s.tr, s.slope:
// the group's table). t0: the transmittance just behind zf.
double FrontHoldout::averageTransmittance(const FrontScratch& s, double zf, double zb, double a,
                                          bool hard, double t0) const {
    const double length = zb - zf;
    const bool uniform = hard || !(a > 0.0);
    const double sigma = uniform ? 0.0 : -std::log1p(-a) / length;
    std::size_t m = std::size_t(std::upper_bound(s.bz.begin(), s.bz.end(), zf) - s.bz.begin());
    // j: the holdout's transmittance times the sample's own (a volume's) at u.
    double sum = 0.0, u = zf, j = t0;
    for (;; ++m) {
        const bool last = m == s.bz.size() || !(s.bz[m] < zb);
        const double v = last ? zb : s.bz[m], d = v - u;
        const double lambda = m == 0 || m == s.bz.size() ? 0.0 : s.slope[m - 1];
        if (j > 0.0 && d > 0.0) {
            const double rate = sigma + lambda, lost = rate > 0.0 ? -std::expm1(-rate * d) : 0.0;
            sum += j * (rate > 0.0 ? lost / rate : d);
            j *= 1.0 - lost;
        }
        if (last) break;
        j = s.tl[m] > 0.0 ? j * (s.tr[m] / s.tl[m]) : 0.0; // the points at v
        u = v;
    }
    return std::min(1.0, uniform ? sum / length : sum * sigma / a);
}

// Group `bit`'s holdout boundaries, sorted, and the transmittance just in front of (tl) and just
// behind (tr) each, in one sweep: the samples passed multiply in whole, the straddling volumes'
// optical depth is linear in depth (a running sum of slopes and offsets), straddling hard
// surfaces multiply their linear ramps.
void FrontHoldout::table(FrontScratch& s, std::uint64_t bit) const {
    s.bz.clear();
    s.byFront.clear();
    for (std::size_t j = 0; j < s.hf.size(); ++j)
        if (s.covers[j] & bit) {
            s.bz.push_back(s.hf[j]);
            s.bz.push_back(s.hb[j]);
            s.byFront.push_back(std::uint32_t(j));
        }
    std::sort(s.bz.begin(), s.bz.end());
    s.bz.erase(std::unique(s.bz.begin(), s.bz.end()), s.bz.end());
    std::sort(s.byFront.begin(), s.byFront.end(),
              [&](std::uint32_t x, std::uint32_t y) { return s.hf[x] < s.hf[y]; });
    s.tl.resize(s.bz.size());
    s.tr.resize(s.bz.size());
    s.active.clear();
    double passed = 1.0, slope = 0.0, offset = 0.0;
    int opaque = 0; // straddling volumes of alpha 1
    std::size_t next = 0;
    for (std::size_t m = 0; m < s.bz.size(); ++m) {
        const double v = s.bz[m];
        // Samples starting before v join; any (joined before or now) ending at or before v pass.
        for (; next < s.byFront.size() && s.hf[s.byFront[next]] < v; ++next)
            s.active.push_back(s.byFront[next]);
        for (std::size_t q = 0; q < s.active.size();) {
            const std::uint32_t j = s.active[q];
            const bool joined = s.hb[j] > s.hf[j] && s.activeSince.size() > j && s.activeSince[j];
            if (s.hb[j] <= v) {
                passed *= 1.0 - s.a[j];
                if (joined && !s.hard[j]) {
                    if (s.a[j] >= 1.0)
                        --opaque;
                    else {
                        slope -= s.logKeep[j] / (s.hb[j] - s.hf[j]);
                        offset -= s.logKeep[j] * s.hf[j] / (s.hb[j] - s.hf[j]);
                    }
                }
                s.active[q] = s.active.back();
                s.active.pop_back();
                continue;
            }
            if (!joined) { // straddles from now on
                if (s.activeSince.size() <= j) s.activeSince.resize(s.hf.size(), 0);
                s.activeSince[j] = 1;
                if (!s.hard[j]) {
                    if (s.a[j] >= 1.0)
                        ++opaque;
                    else {
                        slope += s.logKeep[j] / (s.hb[j] - s.hf[j]);
                        offset += s.logKeep[j] * s.hf[j] / (s.hb[j] - s.hf[j]);
                    }
                }
            }
            ++q;
        }
        double t = opaque ? 0.0 : passed * std::exp(slope * v - offset);
        for (std::uint32_t j : s.active)
            if (s.hard[j]) t *= 1.0 - s.a[j] * (v - s.hf[j]) / (s.hb[j] - s.hf[j]);
        s.tl[m] = std::min(1.0, t);
        // Points at v absorb between tl and tr.
        double points = 1.0;
        for (std::size_t q = next; q < s.byFront.size() && s.hf[s.byFront[q]] == v; ++q)
            if (s.hb[s.byFront[q]] == v) points *= 1.0 - s.a[s.byFront[q]];
        s.tr[m] = s.tl[m] * points;
    }
    // Between two boundaries the transmittance falls exponentially at rate slope.
    s.slope.resize(s.bz.size());
    for (std::size_t m = 0; m + 1 < s.bz.size(); ++m)
        s.slope[m] = !(s.tr[m] > 0.0) ? 0.0
                     : !(s.tl[m + 1] > 0.0)
                         ? std::numeric_limits<double>::infinity()
                         : std::log(s.tr[m] / s.tl[m + 1]) / (s.bz[m + 1] - s.bz[m]);
    for (std::uint32_t j : s.byFront)
        if (j < s.activeSince.size()) s.activeSince[j] = 0;
}

// The transmittance just in front of z (`after`: just behind it) from the group's table: between
// two boundaries, exponential between the values there (exact for volumes).
double FrontHoldout::lookup(const FrontScratch& s, double z, bool after) const {
    const std::size_t m = std::size_t(std::lower_bound(s.bz.begin(), s.bz.end(), z) - s.bz.begin());
    if (m < s.bz.size() && s.bz[m] == z) return after ? s.tr[m] : s.tl[m];
    if (m == 0) return 1.0;
    if (m == s.bz.size()) return s.tr[m - 1];
    const double t0 = s.tr[m - 1];
    return t0 > 0.0 ? t0 * std::exp(-s.slope[m - 1] * (z - s.bz[m - 1])) : 0.0;
}

void FrontHoldout::pixel(int x, int y, FrontScratch& s, SampleBlock& out) const {
    const SampleRange r = src_.samples(x, y);
    split(x, y, r, s);
    const std::size_t nh = s.hf.size(), ng = s.groups.size(), na = alphas_.size();
    if (nh == 0) {
        for (std::size_t k = r.begin; k < r.end(); ++k) copy(k, src_.masks()[k], out);
        out.endPixel();
        return;
    }
    const std::uint64_t work = std::uint64_t(r.count) * ng;
    if (limits_.maxPiecesPerPixel && work > limits_.maxPiecesPerPixel)
        throwOverWorkLimit("holdout: ", x, y, r.count + nh,
                           piecesOverLimit(limits_.maxPiecesPerPixel, " times subpixel groups"));
    if (limits_.maxStepsPerPixel && work * nh > limits_.maxStepsPerPixel)
        throwOverWorkLimit("holdout: ", x, y, r.count + nh,
                           stepsOverLimit(limits_.maxStepsPerPixel));
    s.order.clear();
    for (std::size_t k = r.begin; k < r.end(); ++k)
        if (usable(src_.zFront()[k], src_.zBack()[k])) s.order.push_back(k);
    auto front = [&](std::size_t k) { return std::min(src_.zFront()[k], src_.zBack()[k]); };
    auto back = [&](std::size_t k) { return std::max(src_.zFront()[k], src_.zBack()[k]); };
    const auto before = [&](std::size_t a, std::size_t b) {
        return front(a) < front(b) || (front(a) == front(b) && back(a) < back(b));
    };
    // Stable; by insertion when short (no allocation; samples come nearly in depth order).
    if (s.order.size() > 64)
        std::stable_sort(s.order.begin(), s.order.end(), before);
    else
        for (std::size_t i = 1; i < s.order.size(); ++i) {
            const std::size_t v = s.order[i];
            std::size_t j = i;
            for (; j > 0 && before(v, s.order[j - 1]); --j) s.order[j] = s.order[j - 1];
            s.order[j] = v;
        }
    const std::size_t n = s.order.size();
    s.srcCovers.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const Mask m = effectiveMask(src_.masks()[s.order[i]]);
        for (std::size_t g = 0; g < ng; ++g)
            if (s.groups[g] & m) s.srcCovers[i] |= std::uint64_t(1) << g;
    }
    // Per group, front to back: the sample adds alpha_k T_src W with the holdout present (W the
    // holdout's transmittance at its front, or averaged over it; T_src: src's samples before it,
    // each taken whole); stored on its own behind the result's samples before it (transmittance
    // T_out) it must hold that / T_out.
    s.scale.assign(n * ng * na, 1.0);
    s.keepSrc.resize(na);
    s.keepOut.resize(na);
    for (std::size_t g = 0; g < ng; ++g) {
        std::fill(s.keepSrc.begin(), s.keepSrc.end(), 1.0);
        std::fill(s.keepOut.begin(), s.keepOut.end(), 1.0);
        const std::uint64_t bit = std::uint64_t(1) << g;
        bool tableReady = false; // s.bz, s.tl, s.tr of this group, made when first needed
        for (std::size_t i = 0; i < n; ++i) {
            if (!(s.srcCovers[i] & bit)) continue;
            const std::size_t k = s.order[i];
            const double z = front(k), zb = back(k);
            if (averaged_ && !tableReady) {
                table(s, bit);
                tableReady = true;
            }
            const double th = averaged_ ? lookup(s, z, false) : transmittance(s, bit, z, false);
            // A thick sample over which the holdout's transmittance varies: averaged (below).
            double t0 = th, t1 = th;
            bool varies = false;
            if (averaged_ && zb > z && !std::isinf(zb) && th > 0.0) {
                t0 = lookup(s, z, true);
                t1 = lookup(s, zb, false);
                // T is non-increasing in depth: equal at both ends, it is constant between.
                varies = t0 != th || t1 != t0;
            }
            double* sc = s.scale.data() + (i * ng + g) * na;
            for (std::size_t q = 0; q < na; ++q) {
                const double a = alphas_[q] >= 0 ? clamp01(src_.channelData(alphas_[q])[k]) : 0.0;
                const double w =
                    // An opaque volume absorbs all at its front (the exact holdout's point).
                    varies && (a < 1.0 || isHardSurface(src_.flags()[k]))
                        ? averageTransmittance(s, z, zb, a, isHardSurface(src_.flags()[k]), t0)
                        : th;
                const double t = w * s.keepSrc[q];
                // Where nothing of the holdout lies in front, T_out = T_src: the factor is 1.
                sc[q] = w == 1.0 && s.keepOut[q] == s.keepSrc[q] ? 1.0
                        : s.keepOut[q] > 0.0                     ? std::min(1.0, t / s.keepOut[q])
                                                                 : 0.0;
                s.keepSrc[q] *= 1.0 - a;
                s.keepOut[q] *= 1.0 - double(float(a * sc[q])); // what the stored value keeps
            }
        }
    }
    // Each src sample, in depth order: one sample per set of groups with the same factors.
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t k = s.order[i];
        const Mask srcMask = src_.masks()[k], m = effectiveMask(srcMask);
        s.distinct.clear();
        s.distinctMask.clear();
        for (std::uint64_t c = s.srcCovers[i]; c; c &= c - 1) {
            const std::uint32_t g = std::uint32_t(__builtin_ctzll(c));
            const double* sc = s.scale.data() + (i * ng + g) * na;
            std::size_t d = 0;
            for (; d < s.distinct.size(); ++d)
                if (std::equal(sc, sc + na, s.scale.data() + (i * ng + s.distinct[d]) * na)) break;
            if (d == s.distinct.size()) {
                s.distinct.push_back(g);
                s.distinctMask.push_back(0);
            }
            s.distinctMask[d] |= s.groups[g];
        }
        for (std::size_t d = 0; d < s.distinct.size(); ++d) {
            const double* sc = s.scale.data() + (i * ng + s.distinct[d]) * na;
            if (std::all_of(sc, sc + na, [](double v) { return !(v > 0.0); }))
                continue; // held out entirely
            const Mask part = s.distinctMask[d] & m;
            const Mask outMask = part == m ? srcMask : part;
            if (std::all_of(sc, sc + na, [](double v) { return v == 1.0; }))
                copy(k, outMask, out);
            else
                scaled(k, outMask, sc, out);
        }
    }
    out.endPixel();
}

} // namespace deep::detail
