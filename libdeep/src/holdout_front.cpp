#include "holdout_front.h"

#include "op_support.h"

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

FrontHoldout::FrontHoldout(const DeepImage& src, const DeepImage& mask, const WorkLimits& limits)
    : src_(src), mask_(mask), limits_(limits) {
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
    s.hard.clear();
    s.groups.assign(1, kMaskFull);
    auto refine = [&](Mask m) {
        m = effectiveMask(m);
        if (m == kMaskFull) return;
        const std::size_t n = s.groups.size();
        for (std::size_t g = 0; g < n; ++g) {
            const Mask in = s.groups[g] & m, rest = s.groups[g] & ~m;
            if (in && rest) {
                s.groups[g] = in;
                s.groups.push_back(rest);
            }
        }
    };
    if (!mask_.contains(x, y)) return;
    const SampleRange h = mask_.samples(x, y);
    for (std::size_t k = h.begin; k < h.end(); ++k) {
        const float zf = mask_.zFront()[k], zb = mask_.zBack()[k];
        if (!usable(zf, zb)) continue;
        const double f = std::min(zf, zb), b = std::max(zf, zb);
        s.hf.push_back(f);
        s.hb.push_back(std::isinf(b) ? f : b); // as the exact holdout: a point at its front
        s.a.push_back(maskAlpha_ >= 0 ? clamp01(mask_.channelData(maskAlpha_)[k]) : 0.0);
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
    std::stable_sort(s.order.begin(), s.order.end(), [&](std::size_t a, std::size_t b) {
        return front(a) < front(b) || (front(a) == front(b) && back(a) < back(b));
    });
    const std::size_t n = s.order.size();
    s.srcCovers.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const Mask m = effectiveMask(src_.masks()[s.order[i]]);
        for (std::size_t g = 0; g < ng; ++g)
            if (s.groups[g] & m) s.srcCovers[i] |= std::uint64_t(1) << g;
    }
    // Per group, front to back: the sample adds alpha_k T_src T_h(front) with the holdout
    // present (T_src: src's samples before it, each taken whole at its front); stored on its own
    // behind the result's samples before it (transmittance T_out) it must hold that / T_out.
    s.scale.assign(n * ng * na, 1.0);
    s.keepSrc.resize(na);
    s.keepOut.resize(na);
    for (std::size_t g = 0; g < ng; ++g) {
        std::fill(s.keepSrc.begin(), s.keepSrc.end(), 1.0);
        std::fill(s.keepOut.begin(), s.keepOut.end(), 1.0);
        const std::uint64_t bit = std::uint64_t(1) << g;
        for (std::size_t i = 0; i < n; ++i) {
            if (!(s.srcCovers[i] & bit)) continue;
            const std::size_t k = s.order[i];
            const double z = front(k);
            double th = 1.0;
            for (std::size_t j = 0; j < nh; ++j) {
                const double f = s.hf[j], b = s.hb[j];
                if (!(f < z) || !(s.covers[j] & bit)) continue;
                if (b <= z || f == b)
                    th *= 1.0 - s.a[j];
                else if (s.hard[j]) // a hard surface's alpha grows linearly through its range
                    th *= 1.0 - s.a[j] * (z - f) / (b - f);
                else // a volume's optical depth does
                    th *= s.a[j] >= 1.0 ? 0.0 : std::exp(std::log1p(-s.a[j]) * (z - f) / (b - f));
            }
            double* sc = s.scale.data() + (i * ng + g) * na;
            for (std::size_t q = 0; q < na; ++q) {
                const double a = alphas_[q] >= 0 ? clamp01(src_.channelData(alphas_[q])[k]) : 0.0;
                const double t = th * s.keepSrc[q];
                // Where nothing of the holdout lies in front, T_out = T_src: the factor is 1.
                sc[q] = th == 1.0 && s.keepOut[q] == s.keepSrc[q] ? 1.0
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
