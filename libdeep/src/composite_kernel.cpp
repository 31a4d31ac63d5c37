#include "composite_kernel.h"

#include "composite_parts.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace deep::detail {

void expMoments(double s, int n, double* out) {
    if (s > double(n) + 1.0) {
        // Upward recurrence I_k = (k I_{k-1} - e^-s) / s: each step scales errors by k/s < 1.
        const double e = std::exp(-s);
        out[0] = -std::expm1(-s) / s;
        for (int k = 1; k <= n; ++k) out[k] = (double(k) * out[k - 1] - e) / s;
        return;
    }
    // I_k = e^-s sum_i s^i k! / (k+i+1)!: all terms positive, no cancellation.
    const double e = std::exp(-s);
    for (int k = 0; k <= n; ++k) {
        double term = 1.0 / double(k + 1), sum = term;
        for (int i = 1; i < 400; ++i) {
            term *= s / double(k + i + 1);
            sum += term;
            if (term < 1e-17 * sum) break;
        }
        out[k] = e * sum;
    }
}

bool isDisjoint(const SampleSet& set, std::size_t count) {
    for (std::size_t i = 1; i < count; ++i)
        if (set.zf[i] < set.zb[i - 1] || (set.zf[i] == set.zf[i - 1] && set.zb[i] == set.zb[i - 1]))
            return false;
    return true;
}

CompositeResult compositeDisjoint(const SampleSet& set, const std::uint64_t* masks,
                                  std::uint64_t group, std::size_t count, double* colorOut) {
    const int nc = set.colorCount;
    for (int c = 0; c < nc; ++c) colorOut[c] = 0.0;
    Accum acc;
    for (std::size_t i = 0; i < count && acc.T > 0.0; ++i) {
        if (!(masks[i] & group)) continue;
        noteFront(acc, set.zf[i], set.alpha[i], set.kind[i]);
        compositeCoincident(acc, 1, &set.alpha[i], &set.color[i * std::size_t(nc)], &set.kind[i],
                            nc, colorOut);
    }
    CompositeResult result;
    result.alpha = acc.alpha;
    result.zNearest = acc.zNearest;
    return result;
}

void sortedDepths(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                  std::vector<double>& depths) {
    depths.clear();
    for (std::size_t k = 0; k < count; ++k) {
        depths.push_back(set.zf[index[k]]);
        depths.push_back(set.zb[index[k]]);
    }
    std::sort(depths.begin(), depths.end());
    depths.erase(std::unique(depths.begin(), depths.end()), depths.end());
}

CompositeResult compositeDirect(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                                int steps, double* colorOut, KernelScratch& sc,
                                const SampleContributions* out) {
    const int nc = set.colorCount;
    for (int c = 0; c < nc; ++c) colorOut[c] = 0.0;
    if (out)
        for (std::size_t k = 0; k < count; ++k) {
            out->alpha[k] = 0.0;
            for (int c = 0; c < nc; ++c) out->color[k * std::size_t(nc) + std::size_t(c)] = 0.0;
        }
    Accum acc;
    CompositeResult result;
    if (count == 0) {
        result.zNearest = kInf;
        return result;
    }

    // Fast path: no two samples overlap or coincide, so each composites whole with "over".
    bool disjoint = true;
    for (std::size_t k = 1; k < count && disjoint; ++k) {
        const std::uint32_t i = index[k], p = index[k - 1];
        if (set.zf[i] < set.zb[p] || (set.zf[i] == set.zf[p] && set.zb[i] == set.zb[p]))
            disjoint = false;
    }
    if (disjoint) {
        for (std::size_t k = 0; k < count && acc.T > 0.0; ++k) {
            const std::uint32_t i = index[k], position = std::uint32_t(k);
            noteFront(acc, set.zf[i], set.alpha[i], set.kind[i]);
            compositeCoincident(acc, 1, &set.alpha[i], &set.color[i * std::size_t(nc)],
                                &set.kind[i], nc, colorOut, out, &position);
        }
        result.alpha = acc.alpha;
        result.zNearest = acc.zNearest;
        return result;
    }

    if (steps <= 0 && !out) return compositeDirectAnalytic(set, index, count, colorOut, sc);

    // General case: sweep the sorted boundaries. At each depth: retire samples that end there,
    // composite point samples there (coincident ones by the merge rule), start thick samples,
    // then integrate the interval to the next depth.
    auto& depths = sc.depths;
    sortedDepths(set, index, count, depths);

    auto& active = sc.active;
    auto& activePos = sc.activePosition;
    auto& piecePos = sc.piecePosition;
    active.clear();
    activePos.clear();
    std::size_t next = 0; // next sample (in index order) not yet started
    std::vector<double>& pieceAlpha = sc.pieceAlpha;
    std::vector<double>& pieceColor = sc.pieceColor;
    std::vector<std::uint8_t>& pieceKind = sc.pieceKind;
    // opticalDepth() of each log sample once it starts, by position in the index list
    sc.opticalDepths.resize(count);
    double* depthOf = sc.opticalDepths.data();

    for (std::size_t d = 0; d < depths.size() && acc.T > 0.0; ++d) {
        const double z = depths[d];
        {
            std::size_t w = 0;
            for (std::size_t q = 0; q < active.size(); ++q)
                if (set.zb[active[q]] > z) {
                    active[w] = active[q];
                    activePos[w++] = activePos[q];
                }
            active.resize(w);
            activePos.resize(w);
        }
        // Point samples at z come first in index order among samples starting at z.
        pieceAlpha.clear();
        pieceColor.clear();
        pieceKind.clear();
        piecePos.clear();
        while (next < count && set.zf[index[next]] == z) {
            const std::uint32_t i = index[next];
            noteFront(acc, z, set.alpha[i], set.kind[i]);
            if (set.zb[i] == z) {
                pieceAlpha.push_back(set.alpha[i]);
                pieceKind.push_back(set.kind[i]);
                piecePos.push_back(std::uint32_t(next));
                pieceColor.insert(pieceColor.end(), &set.color[i * std::size_t(nc)],
                                  &set.color[(i + 1) * std::size_t(nc)]);
            } else {
                active.push_back(i);
                activePos.push_back(std::uint32_t(next));
                if (!isHard(set.kind[i])) depthOf[next] = opticalDepth(set.alpha[i]);
            }
            ++next;
        }
        compositeCoincident(acc, pieceAlpha.size(), pieceAlpha.data(), pieceColor.data(),
                            pieceKind.data(), nc, colorOut, out, piecePos.data());
        if (active.empty() || d + 1 >= depths.size() || acc.T <= 0.0) continue;

        // The interval [z, z1]: per active sample, over t in [0, 1] (z = z0 + t * dz),
        // log samples absorb at constant rate s_i, hard samples with transmittance 1 - beta_j t.
        const double z1 = depths[d + 1], dz = z1 - z;
        double S = 0.0;
        int m = 0;
        auto& beta = sc.beta; // betas of hard samples, in active order
        beta.clear();
        for (std::size_t q = 0; q < active.size(); ++q) {
            const std::uint32_t i = active[q];
            const double L = set.zb[i] - set.zf[i], a = set.alpha[i];
            if (isHard(set.kind[i])) {
                const double g = 1.0 - a * (z - set.zf[i]) / L; // 1 - A_i(z0)
                beta.push_back(g > 0.0 ? std::min(1.0, a * dz / (L * g)) : 1.0);
                ++m;
            } else {
                S += depthOf[activePos[q]] * dz / L;
            }
        }
        sc.steps += (std::uint64_t(active.size()) + std::uint64_t(m) * std::uint64_t(m)) *
                    std::uint64_t(std::max(1, steps));
        if (sc.stepLimit && sc.steps > sc.stepLimit) throw StepLimitExceeded{sc.stepLimit};
        if (steps <= 0) {
            // Analytic: integral of exp(-S t) * prod(1 - beta t) [/ (1 - beta_j t)].
            std::vector<double>& Jj = sc.hardIntegrals;
            const std::vector<double>& betaCopy = beta;
            Jj.resize(std::size_t(m));
            const double J0 = hardIntervalIntegrals(S, betaCopy.data(), m, Jj.data());
            int j = 0;
            double keep = std::exp(-S);
            for (std::size_t q = 0; q < active.size(); ++q) {
                const std::uint32_t i = active[q];
                const double L = set.zb[i] - set.zf[i], a = set.alpha[i];
                const double* col = &set.color[i * std::size_t(nc)];
                double J, rate; // integral weight, and absorption per unit of it
                if (isHard(set.kind[i])) {
                    J = Jj[std::size_t(j)];
                    rate = betaCopy[std::size_t(j)];
                    keep *= 1.0 - rate;
                    ++j;
                } else {
                    J = J0;
                    rate = depthOf[activePos[q]] * dz / L;
                }
                if (isMatte(set.kind[i])) continue;
                // Emission per unit of J: (c/a) * rate, or for a == 0 the pure emission c dz / L.
                const double e = a > 0.0 ? rate / a : dz / L;
                for (int c = 0; c < nc; ++c) colorOut[c] += acc.T * col[c] * e * J;
                acc.alpha += acc.T * rate * J;
                if (out) {
                    const std::size_t k = activePos[q];
                    for (int c = 0; c < nc; ++c)
                        out->color[k * std::size_t(nc) + std::size_t(c)] += acc.T * col[c] * e * J;
                    out->alpha[k] += acc.T * rate * J;
                }
            }
            acc.T *= keep;
        } else {
            // Numeric: `steps` equal slices; in each, every active sample's piece (the exact
            // split rule) composites with the others as coincident pieces.
            for (int s = 0; s < steps && acc.T > 0.0; ++s) {
                const double t0 = double(s) / steps, t1 = double(s + 1) / steps;
                pieceAlpha.clear();
                pieceColor.clear();
                pieceKind.clear();
                int j = 0;
                for (std::size_t q = 0; q < active.size(); ++q) {
                    const std::uint32_t i = active[q];
                    const double L = set.zb[i] - set.zf[i], a = set.alpha[i];
                    const double* col = &set.color[i * std::size_t(nc)];
                    double pa;
                    if (isHard(set.kind[i])) {
                        const double b = beta[std::size_t(j++)];
                        pa = b * (t1 - t0) / (1.0 - b * t0);
                        if (!(pa <= 1.0)) pa = 1.0;
                    } else {
                        pa = -std::expm1(-depthOf[activePos[q]] * dz / L * (t1 - t0));
                    }
                    const double f = a > 0.0 ? pa / a : dz / L * (t1 - t0);
                    pieceAlpha.push_back(pa);
                    pieceKind.push_back(set.kind[i]);
                    for (int c = 0; c < nc; ++c) pieceColor.push_back(col[c] * f);
                }
                compositeCoincident(acc, pieceAlpha.size(), pieceAlpha.data(), pieceColor.data(),
                                    pieceKind.data(), nc, colorOut, out, activePos.data());
            }
        }
    }
    result.alpha = acc.alpha;
    result.zNearest = acc.zNearest;
    return result;
}

CompositeResult composite(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          int steps, double* colorOut, KernelScratch& sc,
                          const SampleContributions* out) {
    if (steps <= 0 && count > kSweepMinSamples)
        for (std::size_t k = 1; k < count; ++k) {
            const std::uint32_t i = index[k], p = index[k - 1];
            if (set.zf[i] < set.zb[p] || (set.zf[i] == set.zf[p] && set.zb[i] == set.zb[p]))
                return compositeSweep(set, index, count, colorOut, sc, out);
        }
    return compositeDirect(set, index, count, steps, colorOut, sc, out);
}

} // namespace deep::detail
