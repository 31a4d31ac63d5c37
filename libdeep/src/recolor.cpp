// recolor(): the output starts as a copy of the deep image (plus the beauty's extra colour
// channels); then, pixel by pixel and alpha group by alpha group, the exact per-sample shares of
// the flatten (pixel_shares.h) decide the new alphas (targetAlpha) and colours.
#include <deep/error.h>
#include <deep/recolor.h>

#include "op_support.h"
#include "pixel_shares.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace deep {
namespace {

constexpr double kTiny = 1e-12;
constexpr double kAlphaTolerance = 1e-7; // solver's target, on exact alphas
constexpr double kAlphaCheck = 1e-6;     // reported as unreached beyond this, on stored alphas

struct Group {
    int alpha = -1;            // output channel of the alpha
    int target = -1;           // beauty plane of the target alpha, -1 = none
    std::vector<int> recolor;  // output channels to recolour
    std::vector<int> beautyOf; // their beauty planes
    std::vector<int> others;   // colour channels of the group the beauty does not have
};

struct Plan {
    std::vector<Channel> channels;
    std::vector<int> sourceOf; // deep channel of each output channel, -1 for added ones
    std::vector<Group> groups;
};

Plan makePlan(const DeepImage& deep, const FlatImage& beauty, const RecolorOptions& o) {
    Plan plan;
    plan.channels = deep.channels();
    for (int c = 0; c < deep.channelCount(); ++c) plan.sourceOf.push_back(c);
    // The beauty's colour channels that the deep image lacks are added.
    std::vector<Channel> beautyChannels;
    for (const std::string& n : beauty.channelNames())
        beautyChannels.push_back({n, ChannelType::Float, ChannelRole::Color, -1});
    assignRoles(beautyChannels);
    for (const Channel& b : beautyChannels)
        if (b.role == ChannelRole::Color && b.name != "Z" && b.name != "ZBack" &&
            findChannel(plan.channels, b.name) < 0) {
            plan.channels.push_back({b.name, ChannelType::Float, ChannelRole::Color, -1});
            plan.sourceOf.push_back(-1);
        }
    assignRoles(plan.channels);
    auto groupOf = [&](int alpha) -> Group& {
        for (Group& g : plan.groups)
            if (g.alpha == alpha) return g;
        plan.groups.push_back({});
        plan.groups.back().alpha = alpha;
        return plan.groups.back();
    };
    for (int c = 0; c < int(plan.channels.size()); ++c) {
        Channel& ch = plan.channels[std::size_t(c)];
        if (ch.role != ChannelRole::Color || ch.name == "Z" || ch.name == "ZBack") continue;
        const int b = beauty.findChannel(ch.name);
        if (b < 0) continue;
        if (ch.alpha < 0)
            throw Error("recolor: the deep image has no alpha channel for '" + ch.name +
                        "', so its colour cannot be shared among the samples");
        Group& g = groupOf(ch.alpha);
        g.recolor.push_back(c);
        g.beautyOf.push_back(b);
        ch.type = ChannelType::Float;
    }
    if (o.targetAlpha)
        for (int c = 0; c < int(plan.channels.size()); ++c) {
            Channel& ch = plan.channels[std::size_t(c)];
            if (ch.role != ChannelRole::Alpha) continue;
            const int b = beauty.findChannel(ch.name);
            if (b < 0) continue;
            groupOf(c).target = b;
            ch.type = ChannelType::Float;
        }
    for (Group& g : plan.groups)
        for (int c = 0; c < int(plan.channels.size()); ++c) {
            Channel& ch = plan.channels[std::size_t(c)];
            if (ch.role == ChannelRole::Color && ch.alpha == g.alpha &&
                std::find(g.recolor.begin(), g.recolor.end(), c) == g.recolor.end()) {
                g.others.push_back(c);
                if (g.target >= 0) ch.type = ChannelType::Float; // rescaled with the alpha
            }
        }
    return plan;
}

struct Scratch {
    detail::PixelShares shares;
    std::vector<double> alpha, base, share, transfer;
};

class Recolorer {
public:
    Recolorer(DeepImage& out, const FlatImage& beauty, const Plan& plan, const RecolorOptions& o)
        : out_(out), beauty_(beauty), plan_(plan), o_(o) {}

    std::atomic<std::size_t> lost{0}, unreached{0};

    void pixel(std::size_t p, Scratch& s) {
        const Box2i& dw = out_.dataWindow();
        const int x = dw.min.x + int(p % std::size_t(out_.width())),
                  y = dw.min.y + int(p / std::size_t(out_.width()));
        const bool inBeauty = beauty_.dataWindow().intersects(Imath::V2i(x, y));
        const std::size_t bp = inBeauty ? beauty_.pixelIndex(x, y) : 0;
        auto beautyValue = [&](int plane) {
            return inBeauty ? double(beauty_.plane(plane)[bp]) : 0.0;
        };
        const SampleRange r = out_.samples(p);
        if (r.count == 0) {
            bool any = false, alpha = false;
            for (const Group& g : plan_.groups) {
                for (int b : g.beautyOf) any = any || beautyValue(b) != 0.0;
                alpha = alpha || (g.target >= 0 && beautyValue(g.target) > kAlphaCheck);
            }
            if (any) ++lost;
            if (alpha) ++unreached;
            return;
        }
        s.shares.prepare(out_, r);
        const WorkLimits& limits = o_.limits;
        if (limits.maxPiecesPerPixel &&
            std::uint64_t(r.count) * s.shares.groupCount() > limits.maxPiecesPerPixel)
            detail::throwOverWorkLimit(
                "recolor: ", x, y, r.count,
                detail::piecesOverLimit(limits.maxPiecesPerPixel, " times subpixel groups"));
        s.shares.startWork(limits.maxStepsPerPixel);
        try {
            recolorPixel(r, inBeauty, bp, s);
        } catch (const detail::StepLimitExceeded& e) {
            detail::throwOverWorkLimit("recolor: ", x, y, r.count, detail::stepsOverLimit(e.limit));
        }
    }

private:
    void recolorPixel(const SampleRange& r, bool inBeauty, std::size_t bp, Scratch& s) {
        auto beautyValue = [&](int plane) {
            return inBeauty ? double(beauty_.plane(plane)[bp]) : 0.0;
        };
        bool lostHere = false;
        for (const Group& g : plan_.groups) {
            float* a = out_.channelData(g.alpha) + r.begin;
            s.alpha.assign(a, a + r.count);
            const double target = g.target >= 0 ? beautyValue(g.target) : NAN;
            if (!std::isnan(target)) retarget(g, r, std::min(1.0, std::max(0.0, target)), s);
            const double F = s.shares.compute(s.alpha.data(), s.share, s.transfer);
            // Checked on the stored (float) alphas, which is what flattening will see.
            if (!std::isnan(target) &&
                std::fabs(F - std::min(1.0, std::max(0.0, target))) > kAlphaCheck)
                ++unreached;
            for (std::size_t i = 0; i < g.recolor.size(); ++i)
                lostHere = !recolor(g.recolor[i], r, beautyValue(g.beautyOf[i]), F, s) || lostHere;
        }
        if (lostHere) ++lost;
    }

    bool matte(const SampleRange& r, std::uint32_t i) const {
        return isMatte(out_.flags()[r.begin + i]);
    }

    // Rescales the group's alphas so that the flattened alpha is `target`; s.alpha gets the new
    // (stored) values.
    void retarget(const Group& g, const SampleRange& r, double target, Scratch& s) {
        s.base = s.alpha;
        for (double& v : s.base) v = std::isfinite(v) ? std::min(1.0, std::max(0.0, v)) : 0.0;
        auto flatAt = [&](double t) {
            for (std::uint32_t i = 0; i < r.count; ++i) {
                const double a = s.base[i];
                s.alpha[i] = matte(r, i) ? a : t <= 1.0 ? t * a : -std::expm1(t * std::log1p(-a));
            }
            return s.shares.compute(s.alpha.data(), s.share, s.transfer) - target;
        };
        double hi = 1.0, fhi = flatAt(1.0);
        double t = 1.0;
        if (std::fabs(fhi) <= kAlphaTolerance) {
            // Already there (the beauty is this image's own flatten): nothing changes.
        } else if (target == 0.0) {
            t = 0.0;
        } else {
            double lo = 0.0, flo = -target;
            if (fhi < 0.0) { // more alpha needed: find a t that is enough
                lo = 1.0, flo = fhi;
                bool any = false;
                for (std::uint32_t i = 0; i < r.count; ++i)
                    any = any || (!matte(r, i) && s.base[i] > 0.0);
                hi = 2.0;
                fhi = any ? flatAt(hi) : flo;
                while (any && fhi < 0.0 && hi < 1e12) {
                    lo = hi, flo = fhi;
                    hi *= 4.0;
                    fhi = flatAt(hi);
                }
                if (!any || fhi < -kAlphaTolerance) {
                    t = any ? hi : 1.0;
                    lo = hi = t;
                }
            }
            // Illinois (safeguarded regula falsi) on [lo, hi], f(lo) < 0 < f(hi).
            int side = 0;
            for (int iter = 0; iter < 100 && hi > lo; ++iter) {
                t = (lo * fhi - hi * flo) / (fhi - flo);
                if (!(t > lo && t < hi)) t = 0.5 * (lo + hi);
                const double f = flatAt(t);
                if (std::fabs(f) <= kAlphaTolerance) break;
                if (f < 0.0) {
                    lo = t, flo = f;
                    if (side == -1) fhi *= 0.5;
                    side = -1;
                } else {
                    hi = t, fhi = f;
                    if (side == 1) flo *= 0.5;
                    side = 1;
                }
            }
        }
        flatAt(t);
        float* a = out_.channelData(g.alpha) + r.begin;
        for (std::uint32_t i = 0; i < r.count; ++i) {
            float stored = float(s.alpha[i]);
            // A log sample of alpha 1 is a point at its front, not the limit of a thick volume
            // of alpha near 1: keep such an alpha below 1 (holdout does the same).
            if (stored >= 1.0f && s.alpha[i] < 1.0) stored = std::nextafter(1.0f, 0.0f);
            // Colours the beauty does not replace keep their unpremultiplied value.
            if (a[i] > 0.0f && stored != a[i])
                for (int c : g.others)
                    out_.channelData(c)[r.begin + i] *= float(double(stored) / double(a[i]));
            a[i] = stored;
            s.alpha[i] = stored; // what flattening the result will see
        }
    }

    // New values of channel c; false when the beauty has colour that no sample can show.
    bool recolor(int c, const SampleRange& r, double C, double F, Scratch& s) {
        float* v = out_.channelData(c) + r.begin;
        if (o_.distribution == RecolorDistribution::Color) {
            double D = 0.0;
            for (std::uint32_t i = 0; i < r.count; ++i) D += double(v[i]) * s.transfer[i];
            // Already the beauty's value (to float rounding): nothing changes, even where almost
            // nothing shows and the ratio would be noise.
            if (std::fabs(C - D) <= 1e-7 * std::max(std::fabs(C), std::fabs(D)) + kTiny * 1e-6)
                return true;
            if (std::isfinite(D) && std::fabs(D) > kTiny) {
                const double k = C / D;
                for (std::uint32_t i = 0; i < r.count; ++i)
                    if (!matte(r, i)) v[i] = float(v[i] * k);
                return true;
            }
        }
        if (F > kTiny) {
            for (std::uint32_t i = 0; i < r.count; ++i) {
                if (matte(r, i)) continue;
                const double a =
                    std::isfinite(s.alpha[i]) ? std::min(1.0, std::max(0.0, s.alpha[i])) : 0.0;
                const double perAlpha = s.transfer[i] > kTiny ? s.share[i] / s.transfer[i] : a;
                v[i] = float(C / F * perAlpha);
            }
            return true;
        }
        double T = 0.0; // no alpha: share emission equally per unit of transfer
        for (std::uint32_t i = 0; i < r.count; ++i)
            if (!matte(r, i)) T += s.transfer[i];
        if (T > kTiny) {
            for (std::uint32_t i = 0; i < r.count; ++i)
                if (!matte(r, i)) v[i] = float(C / T);
            return true;
        }
        return C == 0.0;
    }

    DeepImage& out_;
    const FlatImage& beauty_;
    const Plan& plan_;
    const RecolorOptions& o_;
};

} // namespace

DeepImage recolor(const DeepImage& deep, const FlatImage& beauty, const RecolorOptions& o,
                  RecolorStats* stats) {
    const Plan plan = makePlan(deep, beauty, o);
    DeepImage out = detail::emptyLike(deep, deep.dataWindow(), plan.channels);
    out.setSampleCounts(deep.sampleCounts());
    const std::size_t n = deep.sampleCount();
    std::copy(deep.zFront(), deep.zFront() + n, out.zFront());
    std::copy(deep.zBack(), deep.zBack() + n, out.zBack());
    std::copy(deep.masks(), deep.masks() + n, out.masks());
    std::copy(deep.flags(), deep.flags() + n, out.flags());
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        const int src = plan.sourceOf[c];
        if (src < 0) continue; // added: zeros
        if (plan.channels[c].type == ChannelType::Uint)
            std::copy(deep.uintData(src), deep.uintData(src) + n, out.uintData(int(c)));
        else
            std::copy(deep.channelData(src), deep.channelData(src) + n, out.channelData(int(c)));
    }

    Recolorer worker(out, beauty, plan, o);
    tbb::enumerable_thread_specific<Scratch> scratch;
    detail::parallelFor(out.pixelCount(), o.threads, 256,
                        [&](const tbb::blocked_range<std::size_t>& r) {
                            Scratch& s = scratch.local();
                            for (std::size_t p = r.begin(); p != r.end(); ++p) worker.pixel(p, s);
                        });
    if (stats) {
        stats->lostPixels = worker.lost;
        stats->unreachedAlpha = worker.unreached;
    }
    return out;
}

} // namespace deep
