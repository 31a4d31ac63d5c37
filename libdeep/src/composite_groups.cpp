#include "composite_groups.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {
namespace {

constexpr std::uint64_t kFull = ~std::uint64_t(0);

// exp(-S) and J0 = (1 - exp(-S)) / S with one call to libm: expm1 where exp(-S) is near 1 (so
// 1 - exp(-S) keeps its digits), exp where it is at most 1/2 (the difference is then exact to
// rounding).
inline double intervalIntegral(double S, double& expMinusS) {
    if (!(S > 0.0)) {
        expMinusS = 1.0;
        return 1.0;
    }
    if (S < 0.6931471805599453) {
        const double em = std::expm1(-S);
        expMinusS = 1.0 + em;
        return -em / S;
    }
    expMinusS = std::exp(-S);
    return (1.0 - expMinusS) / S;
}

} // namespace

bool groupsShareVolumes(const SampleSet& set, const std::uint64_t* masks, std::size_t count) {
    bool other = false; // branch-free: points and volumes alternate
    for (std::size_t j = 0; j < count; ++j)
        other |= (set.zb[j] != set.zf[j]) & (isHard(set.kind[j]) | (masks[j] != kFull));
    return !other;
}

namespace {

// compositeGroups() for NC colour channels (NC = 0: set.colorCount of them), so that the colour
// loops of the common counts have constant bounds and their sums stay in registers.
template <int NC>
void groupPass(const SampleSet& set, const std::uint64_t* masks, std::size_t count,
               const std::uint64_t* groups, std::size_t groupCount, double* colorOut,
               CompositeResult* results, KernelScratch& kernel, GroupScratch& sc) {
    const int nc = NC > 0 ? NC : set.colorCount;
    const std::size_t ng = groupCount;
    const std::uint64_t all = ng >= 64 ? kFull : (std::uint64_t(1) << ng) - 1;
    std::fill(colorOut, colorOut + ng * std::size_t(nc), 0.0);
    sc.acc.assign(ng, Accum{});

    // The groups each sample covers, and each volume's absorption and emission per unit depth.
    sc.touched.resize(count);
    sc.rate.resize(count);
    sc.litRate.resize(count);
    sc.emission.resize(count * std::size_t(nc));
    for (std::size_t j = 0; j < count; ++j) {
        const std::uint64_t m = masks[j];
        std::uint64_t t = all;
        if (m != kFull) {
            t = 0;
            for (std::size_t g = 0; g < ng; ++g) t |= std::uint64_t((m & groups[g]) != 0) << g;
        }
        sc.touched[j] = t;
        if (set.zb[j] == set.zf[j]) continue;
        const double invL = 1.0 / (set.zb[j] - set.zf[j]), a = set.alpha[j];
        const double od = opticalDepth(a); // finite: log samples of alpha 1 are points
        const double k = od * invL;
        const double e = a > 0.0 ? (od / a) * invL : invL; // emission of colour c: col[c] * e
        const bool matte = isMatte(set.kind[j]);
        sc.rate[j] = k;
        sc.litRate[j] = matte ? 0.0 : k;
        for (int c = 0; c < nc; ++c)
            sc.emission[j * std::size_t(nc) + std::size_t(c)] =
                matte ? 0.0 : set.color[j * std::size_t(nc) + std::size_t(c)] * e;
    }

    // The events in depth order without a list of them: the next depth is the nearer of the
    // next front and the nearest back of the active volumes (the fronts are in order).
    auto& active = sc.active;
    auto& points = sc.points;
    active.clear();
    double R = 0.0, litR = 0.0;
    double fixed[NC > 0 ? NC : 1] = {};
    if (NC == 0) sc.sums.assign(std::size_t(nc), 0.0); // any number of colour channels
    double* sum = NC > 0 ? fixed : sc.sums.data();
    std::uint64_t live = all; // groups whose transmittance is still above 0
    std::uint64_t steps = 0;
    std::size_t next = 0;
    for (double z = count ? set.zf[0] : kInf; live && (next < count || !active.empty());) {
        double nearestBack = kInf;
        bool retired = false;
        {
            std::size_t w = 0;
            for (std::size_t q = 0; q < active.size(); ++q) {
                const double b = set.zb[active[q]];
                if (b > z) {
                    active[w++] = active[q];
                    nearestBack = std::min(nearestBack, b);
                }
            }
            retired = w != active.size();
            active.resize(w);
        }
        // The sums over the active volumes in their order: recomputed when one ended (no
        // cancellation), extended when one starts (the same operations as recomputing).
        if (retired) {
            R = litR = 0.0;
            for (int c = 0; c < nc; ++c) sum[c] = 0.0;
            for (const std::uint32_t j : active) {
                R += sc.rate[j];
                litR += sc.litRate[j];
                const double* e = sc.emission.data() + j * std::size_t(nc);
                for (int c = 0; c < nc; ++c) sum[c] += e[c];
            }
        }
        points.clear();
        while (next < count && set.zf[next] == z) {
            const std::size_t j = next++;
            for (std::uint64_t t = sc.touched[j] & live; t; t &= t - 1)
                noteFront(sc.acc[std::size_t(__builtin_ctzll(t))], z, set.alpha[j], set.kind[j]);
            if (set.zb[j] == z) {
                points.push_back(std::uint32_t(j));
            } else {
                active.push_back(std::uint32_t(j));
                nearestBack = std::min(nearestBack, set.zb[j]);
                R += sc.rate[j];
                litR += sc.litRate[j];
                const double* e = sc.emission.data() + j * std::size_t(nc);
                for (int c = 0; c < nc; ++c) sum[c] += e[c];
            }
        }
        if (points.size() == 1) {
            const std::size_t j = points[0];
            for (std::uint64_t t = sc.touched[j] & live; t; t &= t - 1) {
                // compositeCoincident() of one piece
                const std::size_t g = std::size_t(__builtin_ctzll(t));
                Accum& acc = sc.acc[g];
                const double a = set.alpha[j];
                if (!isMatte(set.kind[j])) {
                    const double* col = set.color + j * std::size_t(nc);
                    double* out = colorOut + g * std::size_t(nc);
                    for (int c = 0; c < nc; ++c) out[c] += acc.T * col[c];
                    acc.alpha += acc.T * a;
                }
                acc.T *= 1.0 - a;
            }
        } else if (!points.empty()) {
            for (std::uint64_t t = live; t; t &= t - 1) {
                const std::size_t g = std::size_t(__builtin_ctzll(t));
                sc.pieceAlpha.clear();
                sc.pieceColor.clear();
                sc.pieceKind.clear();
                for (const std::uint32_t j : points) {
                    if (!(sc.touched[j] >> g & 1)) continue;
                    sc.pieceAlpha.push_back(set.alpha[j]);
                    sc.pieceKind.push_back(set.kind[j]);
                    sc.pieceColor.insert(sc.pieceColor.end(), set.color + j * std::size_t(nc),
                                         set.color + (j + 1) * std::size_t(nc));
                }
                compositeCoincident(sc.acc[g], sc.pieceAlpha.size(), sc.pieceAlpha.data(),
                                    sc.pieceColor.data(), sc.pieceKind.data(), nc,
                                    colorOut + g * std::size_t(nc));
            }
        }
        if (!points.empty())
            for (std::uint64_t t = live; t; t &= t - 1) {
                const std::size_t g = std::size_t(__builtin_ctzll(t));
                if (!(sc.acc[g].T > 0.0)) live &= ~(std::uint64_t(1) << g);
            }
        const double z1 = std::min(next < count ? set.zf[next] : kInf, nearestBack);
        if (active.empty() || !live) { // (with active volumes z1 is finite: their backs are)
            z = z1;
            continue;
        }
        const double dz = z1 - z;
        double keep;
        const double w = intervalIntegral(dz * R, keep) * dz;
        const double da = w * litR;
        steps += active.size() * std::uint64_t(__builtin_popcountll(live));
        for (std::uint64_t t = live; t; t &= t - 1) {
            const std::size_t g = std::size_t(__builtin_ctzll(t));
            Accum& acc = sc.acc[g];
            double* out = colorOut + g * std::size_t(nc);
            const double Tw = acc.T * w;
            for (int c = 0; c < nc; ++c) out[c] += Tw * sum[c];
            acc.alpha += acc.T * da;
            acc.T *= keep;
            if (!(acc.T > 0.0)) live &= ~(std::uint64_t(1) << g);
        }
        z = z1;
    }
    kernel.steps += steps;
    for (std::size_t g = 0; g < ng; ++g) {
        results[g].alpha = sc.acc[g].alpha;
        results[g].zNearest = sc.acc[g].zNearest;
    }
}

} // namespace

void compositeGroups(const SampleSet& set, const std::uint64_t* masks, std::size_t count,
                     const std::uint64_t* groups, std::size_t groupCount, double* colorOut,
                     CompositeResult* results, KernelScratch& kernel, GroupScratch& scratch) {
    switch (set.colorCount) {
    case 1:
        return groupPass<1>(set, masks, count, groups, groupCount, colorOut, results, kernel,
                            scratch);
    case 3:
        return groupPass<3>(set, masks, count, groups, groupCount, colorOut, results, kernel,
                            scratch);
    case 4:
        return groupPass<4>(set, masks, count, groups, groupCount, colorOut, results, kernel,
                            scratch);
    default:
        return groupPass<0>(set, masks, count, groups, groupCount, colorOut, results, kernel,
                            scratch);
    }
}

} // namespace deep::detail
