// compositeDirectAnalytic(): compositeDirect() in analytic mode without per-sample shares, with
// the same arithmetic in the same order (so the same bits) and less bookkeeping: the active
// samples' depths, lengths and optical depths are kept side by side, each log sample's rate is
// computed once an interval, and an interval without a thick hard surface (m = 0, every interval
// of a render whose hard surfaces are points) takes I_0 inline and shares its exp(-S) with the
// transmittance instead of calling expMoments() and exp() again.
#include "composite_kernel.h"
#include "composite_parts.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {
namespace {

// expMoments(S, 0, &out) and exp(-S) together: the same operations, exp(-S) evaluated once.
inline double momentZero(double S, double& expMinusS) {
    expMinusS = std::exp(-S);
    if (S > 1.0) return -std::expm1(-S) / S;
    double term = 1.0, sum = term;
    for (int i = 1; i < 400; ++i) {
        term *= S / double(i + 1);
        sum += term;
        if (term < 1e-17 * sum) break;
    }
    return expMinusS * sum;
}

// Sorted distinct depths into sc.depths from position `at` on: the fronts of index[begin..count)
// (ascending in index order) merged with the backs of its thick samples and of `started`, the
// backs sorted by insertion (a group holds few). From the start, the same list as sorting every
// front and back and removing duplicates. False when the fronts are not ascending (outside the
// contract): from the start the list is then sorted as compositeDirect sorts it.
bool boundaries(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                KernelScratch& sc, std::size_t begin = 0,
                const std::vector<std::uint32_t>* started = nullptr, std::size_t at = 0) {
    auto& depths = sc.depths;
    bool ascending = true;
    for (std::size_t k = begin + 1; k < count && ascending; ++k)
        ascending = set.zf[index[k - 1]] <= set.zf[index[k]];
    if (!ascending) {
        if (begin != 0 || at != 0) return false;
        sortedDepths(set, index, count, depths);
        return false;
    }
    auto& backs = sc.hardIntegrals; // free until the first interval
    const std::size_t extra = started ? started->size() : 0;
    backs.resize(count - begin + extra);
    std::size_t nb = 0;
    for (std::size_t k = 0; k < extra; ++k) backs[nb++] = set.zb[(*started)[k]];
    for (std::size_t k = begin; k < count; ++k) { // branch-free: points and volumes alternate
        const std::uint32_t i = index[k];
        backs[nb] = set.zb[i];
        nb += set.zb[i] != set.zf[i];
    }
    for (std::size_t k = 1; k < nb; ++k) {
        const double b = backs[k];
        std::size_t p = k;
        while (p > 0 && backs[p - 1] > b) {
            backs[p] = backs[p - 1];
            --p;
        }
        backs[p] = b;
    }
    depths.resize(at + count - begin + nb);
    double* out = depths.data();
    std::size_t f = begin, b = 0, n = at;
    double last = 0.0;
    while (f < count && b < nb) {
        const double x = set.zf[index[f]], y = backs[b];
        const bool front = x <= y;
        const double z = front ? x : y;
        f += front;
        b += !front;
        out[n] = z;
        n += n == at || last != z;
        last = z;
    }
    for (; f < count; ++f) {
        const double z = set.zf[index[f]];
        out[n] = z;
        n += n == at || last != z;
        last = z;
    }
    for (; b < nb; ++b) {
        const double z = backs[b];
        out[n] = z;
        n += n == at || last != z;
        last = z;
    }
    depths.resize(n);
    return true;
}

// The direct path's loop, split so that a run can stop before an interval and another resume
// there: events() at one depth (retire, start, coincident points), then interval() to the next.
struct Engine {
    const SampleSet& set;
    const std::uint32_t* index;
    std::size_t count;
    double* colorOut;
    KernelScratch& sc;
    int nc;
    Accum acc;
    std::size_t next = 0; // next sample (in index order) not yet started

    void events(double z) {
        auto& active = sc.active;
        auto& od = sc.opticalDepths;
        auto& length = sc.emission;
        {
            std::size_t w = 0;
            for (std::size_t q = 0; q < active.size(); ++q)
                if (set.zb[active[q]] > z) {
                    active[w] = active[q];
                    od[w] = od[q];
                    length[w++] = length[q];
                }
            active.resize(w);
            od.resize(w);
            length.resize(w);
        }
        // Point samples at z first (in index order among samples starting at z), as coincident
        // pieces; a lone one straight from the set.
        auto& pieceAlpha = sc.pieceAlpha;
        auto& pieceColor = sc.pieceColor;
        auto& pieceKind = sc.pieceKind;
        std::size_t points = 0;
        std::uint32_t point = 0;
        while (next < count && set.zf[index[next]] == z) {
            const std::uint32_t i = index[next];
            noteFront(acc, z, set.alpha[i], set.kind[i]);
            if (set.zb[i] == z) {
                if (points == 1) {
                    pieceAlpha.assign(1, set.alpha[point]);
                    pieceKind.assign(1, set.kind[point]);
                    pieceColor.assign(&set.color[point * std::size_t(nc)],
                                      &set.color[(point + 1) * std::size_t(nc)]);
                }
                if (points >= 1) {
                    pieceAlpha.push_back(set.alpha[i]);
                    pieceKind.push_back(set.kind[i]);
                    pieceColor.insert(pieceColor.end(), &set.color[i * std::size_t(nc)],
                                      &set.color[(i + 1) * std::size_t(nc)]);
                }
                point = i;
                ++points;
            } else {
                active.push_back(i);
                od.push_back(isHard(set.kind[i]) ? 0.0 : opticalDepth(set.alpha[i]));
                length.push_back(set.zb[i] - set.zf[i]);
            }
            ++next;
        }
        if (points == 1)
            compositeCoincident(acc, 1, &set.alpha[point], &set.color[point * std::size_t(nc)],
                                &set.kind[point], nc, colorOut);
        else if (points > 1)
            compositeCoincident(acc, points, pieceAlpha.data(), pieceColor.data(), pieceKind.data(),
                                nc, colorOut);
    }

    // The interval [z, z1], as compositeDirect integrates it.
    void interval(double z, double z1) {
        const auto& active = sc.active;
        const auto& od = sc.opticalDepths;
        const auto& length = sc.emission;
        auto& rate = sc.rate;
        const double dz = z1 - z;
        double S = 0.0;
        int m = 0;
        auto& beta = sc.beta;
        beta.clear();
        rate.resize(active.size());
        for (std::size_t q = 0; q < active.size(); ++q) {
            const std::uint32_t i = active[q];
            const double L = length[q];
            if (isHard(set.kind[i])) {
                const double a = set.alpha[i];
                const double g = 1.0 - a * (z - set.zf[i]) / L;
                beta.push_back(g > 0.0 ? std::min(1.0, a * dz / (L * g)) : 1.0);
                ++m;
            } else {
                rate[q] = od[q] * dz / L;
                S += rate[q];
            }
        }
        sc.steps += std::uint64_t(active.size()) + std::uint64_t(m) * std::uint64_t(m);
        if (sc.stepLimit && sc.steps > sc.stepLimit) throw StepLimitExceeded{sc.stepLimit};
        double keep, J0;
        const double* Jj = nullptr;
        if (m == 0) {
            J0 = momentZero(S, keep);
        } else {
            sc.hardIntegrals.resize(std::size_t(m));
            J0 = hardIntervalIntegrals(S, beta.data(), m, sc.hardIntegrals.data());
            Jj = sc.hardIntegrals.data();
            keep = std::exp(-S);
        }
        int j = 0;
        for (std::size_t q = 0; q < active.size(); ++q) {
            const std::uint32_t i = active[q];
            const double L = length[q], a = set.alpha[i];
            const double* col = &set.color[i * std::size_t(nc)];
            double J, r;
            if (isHard(set.kind[i])) {
                J = Jj[j];
                r = beta[std::size_t(j)];
                keep *= 1.0 - r;
                ++j;
            } else {
                J = J0;
                r = rate[q];
            }
            if (isMatte(set.kind[i])) continue;
            const double e = a > 0.0 ? r / a : dz / L;
            for (int c = 0; c < nc; ++c) colorOut[c] += acc.T * col[c] * e * J;
            acc.alpha += acc.T * r * J;
        }
        acc.T *= keep;
    }

    // The loop of compositeDirect from depth d on, its events at d already done when `resumed`.
    // With `prefix`, stops before the first interval that ends at or beyond `zStop` (or at the
    // last depth) and keeps the state there.
    void run(std::size_t d, bool resumed, double zStop, DirectPrefix* prefix) {
        const std::vector<double>& depths = sc.depths;
        for (; d < depths.size() && acc.T > 0.0; ++d) {
            if (!resumed) events(depths[d]);
            resumed = false;
            if (prefix && (d + 1 >= depths.size() || depths[d + 1] >= zStop)) {
                keepState(*prefix, d);
                return;
            }
            if (sc.active.empty() || d + 1 >= depths.size() || acc.T <= 0.0) continue;
            interval(depths[d], depths[d + 1]);
        }
        if (prefix) keepState(*prefix, depths.size());
    }

    void keepState(DirectPrefix& p, std::size_t d) const {
        p.valid = true;
        p.depth = d;
        p.z = d < sc.depths.size() ? sc.depths[d] : 0.0;
        p.T = acc.T;
        p.alpha = acc.alpha;
        p.zNearest = acc.zNearest;
        p.next = next;
        p.color.assign(colorOut, colorOut + nc);
        p.active = sc.active;
        p.opticalDepths = sc.opticalDepths;
        p.lengths = sc.emission;
        p.index.assign(index, index + next);
    }

    CompositeResult result() const {
        CompositeResult r;
        r.alpha = acc.alpha;
        r.zNearest = acc.zNearest;
        return r;
    }
};

} // namespace

CompositeResult compositeDirectAnalytic(const SampleSet& set, const std::uint32_t* index,
                                        std::size_t count, double* colorOut, KernelScratch& sc) {
    std::fill(colorOut, colorOut + set.colorCount, 0.0);
    boundaries(set, index, count, sc);
    sc.active.clear();
    sc.opticalDepths.clear();
    sc.emission.clear();
    Engine e{set, index, count, colorOut, sc, set.colorCount, {}, 0};
    e.run(0, false, 0.0, nullptr);
    return e.result();
}

void directAnalyticPrefix(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          double zStop, KernelScratch& sc, DirectPrefix& prefix) {
    prefix.valid = false;
    boundaries(set, index, count, sc);
    if (sc.depths.empty() || !(sc.depths[0] < zStop)) return;
    sc.active.clear();
    sc.opticalDepths.clear();
    sc.emission.clear();
    prefix.color.assign(std::size_t(set.colorCount), 0.0);
    const std::uint64_t steps = sc.steps;
    Engine e{set, index, count, prefix.color.data(), sc, set.colorCount, {}, 0};
    e.run(0, false, zStop, &prefix);
    prefix.steps = sc.steps - steps; // counted by each group that resumes from it
    sc.steps = steps;
}

bool directAnalyticResume(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          const DirectPrefix& prefix, double* colorOut, KernelScratch& sc,
                          CompositeResult& result) {
    // The group must start with the prefix's started samples and start nothing else at or in
    // front of its last depth; then its depths up to there are the prefix's.
    const std::size_t next = prefix.next, d = prefix.depth;
    if (next > count || !std::equal(prefix.index.begin(), prefix.index.end(), index)) return false;
    const bool done = prefix.T <= 0.0; // nothing behind counts
    if (!done) {
        if (next < count && !(set.zf[index[next]] > prefix.z)) return false;
        // Only the depths from the prefix's last one on are read.
        sc.depths.resize(d + 1);
        sc.depths[d] = prefix.z;
        if (!boundaries(set, index, count, sc, next, &prefix.active, d + 1)) return false;
    }
    sc.steps += prefix.steps;
    if (sc.stepLimit && sc.steps > sc.stepLimit) throw StepLimitExceeded{sc.stepLimit};
    std::copy(prefix.color.begin(), prefix.color.end(), colorOut);
    sc.active = prefix.active;
    sc.opticalDepths = prefix.opticalDepths;
    sc.emission = prefix.lengths;
    Engine e{set,
             index,
             count,
             colorOut,
             sc,
             set.colorCount,
             {prefix.T, prefix.alpha, prefix.zNearest},
             prefix.next};
    if (!done) e.run(d, true, 0.0, nullptr);
    result = e.result();
    return true;
}

} // namespace deep::detail
