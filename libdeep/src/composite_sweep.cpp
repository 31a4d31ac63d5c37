// compositeSweep(): the analytic exact model as one sweep over the sorted depth boundaries.
//
// Between two consecutive boundaries a log sample i absorbs at the constant rate
// r_i = -log(1 - a_i) / (zb_i - zf_i) per unit depth and emits e_i c_i per unit depth (e_i = r_i /
// a_i, or 1 / (zb_i - zf_i) for a_i == 0). Every log sample active in an interval therefore enters
// its integrals only through the sums R = sum r_i (transmittance), A = sum of the non-matte r_i
// (alpha) and C = sum of the non-matte e_i c_i (colour), and its own share is r_i (or e_i c_i)
// times the interval's weight w = T0 * dz * J0. The sums are added to at a sample's front and taken
// away at its back; each sample's share is the running integral W = sum w differenced between its
// back and its front. Hard surfaces keep their per-interval polynomial (they are visited in each
// interval they are active in).
//
// Numerics: the sums are Neumaier-compensated, so adding and removing rates that differ by many
// orders of magnitude (a thin dense puff inside a faint fog) leaves the small ones exact to about
// eps^2 of the large ones; they are reset to exact zero when no log sample is active, and
// recomputed from the active samples when the terms that passed through them exceed the
// remaining sum 2^30 times. W is compensated too, so a sample's difference keeps its digits.
#include "composite_kernel.h"
#include "composite_parts.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>

namespace deep::detail {
namespace {

// A sum that keeps the rounding error of its additions (Neumaier's variant of Kahan's).
struct Compensated {
    double sum = 0.0, error = 0.0;
    void add(double x) {
        const double t = sum + x;
        error += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
        sum = t;
    }
    double value() const { return sum + error; }
};

// 1 / k! for k = 0..9.
constexpr double kInverseFactorial[10] = {1.0,         1.0,         1.0 / 2,   1.0 / 6,
                                          1.0 / 24,    1.0 / 120,   1.0 / 720, 1.0 / 5040,
                                          1.0 / 40320, 1.0 / 362880};

// Recompute the running sums once the terms that went through them exceed what remains by this.
constexpr double kCancellationBound = 1073741824.0; // 2^30

// 1 / k for k < 80: the series below multiply instead of dividing.
struct Reciprocals {
    double of[80];
    constexpr Reciprocals() : of() {
        for (int k = 1; k < 80; ++k) of[k] = 1.0 / k;
    }
};
constexpr Reciprocals kReciprocal;

// I_k = integral over [0,1] of t^k exp(-s t), k = 0..n (n <= 12), for s < 1: the series for I_n,
// then the downward recurrence I_{k-1} = (s I_k + e^-s) / k, which shrinks errors (s / k < 1).
void expMomentsSmallRate(double s, int n, double* out) {
    const double e = std::exp(-s);
    double term = kReciprocal.of[n + 1], sum = term;
    for (int i = 1; i < 60; ++i) {
        term *= s * kReciprocal.of[n + i + 1];
        sum += term;
        if (term < 1e-17 * sum) break;
    }
    out[n] = e * sum;
    for (int k = n; k >= 1; --k) out[k - 1] = (s * out[k] + e) * kReciprocal.of[k];
}

// Above this many hard surfaces in an interval, Gauss-Legendre (hardIntervalQuadrature).
constexpr int kMaxClosedForm = 12;

// Above this many active hard surfaces (and without per-sample shares) the far ones go into
// running sums (FarRamps); the kNearSurfaces with the nearest roots stay visited one by one.
constexpr std::size_t kFarMinSurfaces = 48;
constexpr std::size_t kNearSurfaces = 8;

// hardIntervalIntegrals() in O(m^2) up to 12 hard surfaces: the product polynomial once, each
// J_j from it divided by (1 - beta_j t) (synthetic division, forward: each step scales errors by
// beta_j <= 1).
double hardIntegrals(double S, const double* beta, int m, double* Jj) {
    constexpr int kMax = kMaxClosedForm;
    double I[kMax + 2], poly[kMax + 2], q[kMax + 2];
    if (S < 1.0)
        expMomentsSmallRate(S, m, I);
    else
        expMoments(S, m, I);
    // poly[k] -= beta_j poly[k - 1] for k = j+1..1, run forward with the old poly[k - 1] in a
    // register: the same operations, but scalar (GCC vectorised the backward loop into 16-byte
    // loads of the 8-byte stores just made, which stall store forwarding).
    // The last pass also sums J0 = sum_k poly[k] I[k] in the order of k, as each poly[k] is made
    // (a separate loop was vectorised the same way).
    poly[0] = 1.0;
    double J0 = 0.0;
    J0 += poly[0] * I[0];
    for (int j = 0; j < m; ++j) {
        poly[j + 1] = 0.0;
        const double b = beta[j];
        double below = poly[0];
        if (j + 1 < m) {
            for (int k = 1; k <= j + 1; ++k) {
                const double old = poly[k];
                poly[k] = old - b * below;
                below = old;
            }
        } else {
            for (int k = 1; k <= j + 1; ++k) {
                const double old = poly[k];
                poly[k] = old - b * below;
                below = old;
                J0 += poly[k] * I[k];
            }
        }
    }
    for (int j = 0; j < m; ++j) {
        q[0] = 1.0;
        double sum = I[0];
        for (int k = 1; k < m; ++k) {
            q[k] = poly[k] + beta[j] * q[k - 1];
            sum += q[k] * I[k];
        }
        Jj[j] = sum;
    }
    return J0;
}

class Sweep {
public:
    Sweep(const SampleSet& set, const std::uint32_t* index, std::size_t count, KernelScratch& sc,
          const SampleContributions* out, double* colorOut)
        : set_(set), index_(index), count_(count), nc_(std::size_t(set.colorCount)), sc_(sc),
          out_(out), colorOut_(colorOut) {
        colorRate_.assign(nc_, Compensated{});
    }

    CompositeResult run() {
        prepare();
        return heap_ ? sweep<true>() : sweep<false>();
    }

private:
    // The sweep, with the ends from the heap (kHeap) or from the sorted list.
    template <bool kHeap>
    CompositeResult sweep() {
        std::size_t next = 0; // next sample to start, in index order
        while (acc_.T > 0.0) {
            if (next >= count_ && endsDone<kHeap>()) break;
            const double z = std::min(next < count_ ? zf(next) : kInf, nextEnd<kHeap>());
            while (!endsDone<kHeap>() && nextEnd<kHeap>() <= z) retire(popEnd<kHeap>());
            // Point samples at z come first in index order among samples starting at z.
            sc_.pieceAlpha.clear();
            sc_.pieceColor.clear();
            sc_.pieceKind.clear();
            sc_.piecePosition.clear();
            while (next < count_ && zf(next) == z) {
                const std::uint32_t i = index_[next];
                noteFront(acc_, z, set_.alpha[i], set_.kind[i]);
                if (set_.zb[i] == z) {
                    sc_.pieceAlpha.push_back(set_.alpha[i]);
                    sc_.pieceKind.push_back(set_.kind[i]);
                    sc_.piecePosition.push_back(std::uint32_t(next));
                    sc_.pieceColor.insert(sc_.pieceColor.end(), color(i), color(i) + nc_);
                } else {
                    start<kHeap>(std::uint32_t(next));
                }
                ++next;
            }
            if (!sc_.pieceAlpha.empty())
                compositeCoincident(acc_, sc_.pieceAlpha.size(), sc_.pieceAlpha.data(),
                                    sc_.pieceColor.data(), sc_.pieceKind.data(), int(nc_),
                                    colorOut_, out_, sc_.piecePosition.data());
            if (sc_.activeLog.empty() && sc_.activeHard.empty()) continue;
            if (acc_.T <= 0.0) break;
            // Something is active, so some back lies beyond z.
            interval(z, std::min(next < count_ ? zf(next) : kInf, nextEnd<kHeap>()));
        }
        // Samples still active when the transmittance ran out: their share up to here.
        for (std::uint32_t k : sc_.activeLog) share(k);
        CompositeResult result;
        result.alpha = acc_.alpha;
        result.zNearest = acc_.zNearest;
        return result;
    }

    double zf(std::size_t k) const { return set_.zf[index_[k]]; }
    double zb(std::size_t k) const { return set_.zb[index_[k]]; }
    const double* color(std::uint32_t i) const { return &set_.color[i * nc_]; }

    void count(std::uint64_t steps) {
        sc_.steps += steps;
        if (sc_.stepLimit && sc_.steps > sc_.stepLimit) throw StepLimitExceeded{sc_.stepLimit};
    }

    // The order in which thick samples end, by (back, position): where the backs come in the
    // order of the fronts (often: equal thicknesses), the list of them; otherwise a min-heap of
    // the started ones, so that samples the sweep never reaches (behind an opaque surface) cost
    // no sorting.
    void prepare() {
        std::vector<std::uint32_t>& ends = sc_.ends;
        // Without a branch: points and thick samples alternate unpredictably.
        ends.resize(count_);
        std::size_t thick = 0;
        for (std::size_t k = 0; k < count_; ++k) {
            ends[thick] = std::uint32_t(k);
            thick += std::size_t(zb(k) > zf(k));
        }
        ends.resize(thick);
        auto byBack = [&](std::uint32_t a, std::uint32_t b) {
            return zb(a) < zb(b) || (zb(a) == zb(b) && a < b);
        };
        heap_ = !std::is_sorted(ends.begin(), ends.end(), byBack);
        sc_.endKeys.clear();
        e_ = 0;
        count(2 * count_);
        sc_.rate.resize(count_);
        sc_.emission.resize(count_);
        sc_.slot.resize(count_);
        if (out_) sc_.frontIntegral.resize(2 * count_);
        sc_.activeLog.clear();
        sc_.activeHard.clear();
        if (!heap_)
            for (std::uint32_t k : ends) setRates(k);
    }

    // Log sample k's absorption per unit depth and emission per unit of colour and depth.
    void setRates(std::uint32_t k) {
        const std::uint32_t i = index_[k];
        if (isHard(set_.kind[i])) return;
        const double L = set_.zb[i] - set_.zf[i], a = set_.alpha[i];
        sc_.rate[k] = opticalDepth(a) / L;
        sc_.emission[k] = isMatte(set_.kind[i]) ? 0.0 : a > 0.0 ? sc_.rate[k] / a : 1.0 / L;
    }

    template <bool kHeap>
    bool endsDone() const {
        return kHeap ? sc_.endKeys.empty() : e_ >= sc_.ends.size();
    }
    template <bool kHeap>
    double nextEnd() const {
        if (kHeap) return sc_.endKeys.empty() ? kInf : sc_.endKeys.front().first;
        return e_ < sc_.ends.size() ? zb(sc_.ends[e_]) : kInf;
    }
    template <bool kHeap>
    std::uint32_t popEnd() {
        if (!kHeap) return sc_.ends[e_++];
        std::vector<std::pair<double, std::uint32_t>>& keys = sc_.endKeys;
        count(heapDepth());
        std::pop_heap(keys.begin(), keys.end(), std::greater<>());
        const std::uint32_t k = keys.back().second;
        keys.pop_back();
        return k;
    }
    template <bool kHeap>
    void pushEnd(std::uint32_t k) {
        if (!kHeap) return;
        std::vector<std::pair<double, std::uint32_t>>& keys = sc_.endKeys;
        // Member by member: a pair built on the stack was copied with a 16-byte load of its two
        // smaller stores (a store-forwarding stall at every push).
        std::pair<double, std::uint32_t>& key = keys.emplace_back();
        key.first = zb(k);
        key.second = k;
        std::push_heap(keys.begin(), keys.end(), std::greater<>());
        count(heapDepth());
    }
    std::uint64_t heapDepth() const {
        // The smallest d >= 1 with 2^d > size.
        const std::uint64_t size = sc_.endKeys.size();
        return size ? std::uint64_t(64 - __builtin_clzll(size)) : 1;
    }

    void addRates(std::uint32_t k, double sign) {
        const std::uint32_t i = index_[k];
        const double r = sc_.rate[k], e = sc_.emission[k];
        rate_.add(sign * r);
        ratePassed_ += r;
        if (!isMatte(set_.kind[i])) alphaRate_.add(sign * r);
        const double* c = color(i);
        for (std::size_t ch = 0; ch < nc_; ++ch) {
            colorRate_[ch].add(sign * e * c[ch]);
            colorPassed_ += std::abs(e * c[ch]);
        }
    }

    template <bool kHeap>
    void start(std::uint32_t k) {
        pushEnd<kHeap>(k);
        const std::uint32_t i = index_[k];
        const bool hard = isHard(set_.kind[i]);
        std::vector<std::uint32_t>& list = hard ? sc_.activeHard : sc_.activeLog;
        sc_.slot[k] = std::uint32_t(list.size());
        list.push_back(k);
        if (hard) {
            startHard(k);
            return;
        }
        if (kHeap) setRates(k); // else all set by prepare()
        addRates(k, 1.0);
        if (out_) {
            sc_.frontIntegral[2 * k] = integral_.sum;
            sc_.frontIntegral[2 * k + 1] = integral_.error;
        }
    }

    void retire(std::uint32_t k) {
        const bool hard = isHard(set_.kind[index_[k]]);
        std::vector<std::uint32_t>& list = hard ? sc_.activeHard : sc_.activeLog;
        const std::uint32_t s = sc_.slot[k], last = list.back();
        list[s] = last;
        sc_.slot[last] = s;
        list.pop_back();
        if (hard) {
            if (far_) retireHard(k);
            return;
        }
        addRates(k, -1.0);
        share(k);
        if (list.empty())
            resetRates();
        else if (ratePassed_ > kCancellationBound * std::abs(rate_.value()) ||
                 colorPassed_ > kCancellationBound * colorMagnitude())
            recomputeRates();
    }

    // Log sample k's part of the result: its rates times the running integral since its front.
    void share(std::uint32_t k) {
        if (!out_) return;
        const std::uint32_t i = index_[k];
        if (isMatte(set_.kind[i])) return;
        const double w = (integral_.sum - sc_.frontIntegral[2 * k]) +
                         (integral_.error - sc_.frontIntegral[2 * k + 1]);
        out_->alpha[k] += sc_.rate[k] * w;
        const double* c = color(i);
        for (std::size_t ch = 0; ch < nc_; ++ch)
            out_->color[k * nc_ + ch] += sc_.emission[k] * c[ch] * w;
    }

    double colorMagnitude() const {
        double m = 0.0;
        for (const Compensated& c : colorRate_) m += std::abs(c.value());
        return m;
    }

    void resetRates() {
        rate_ = alphaRate_ = Compensated{};
        colorRate_.assign(nc_, Compensated{});
        ratePassed_ = colorPassed_ = 0.0;
    }

    void recomputeRates() {
        resetRates();
        for (std::uint32_t k : sc_.activeLog) addRates(k, 1.0);
        count(sc_.activeLog.size());
    }

    // Hard surface k's root r = zf + L / a (where its ramp 1 - A(z) reaches 0) beyond depth c,
    // for c inside it: (zb - c) + L (1 - a) / a, a sum of two terms >= 0. Infinite for a == 0
    // (no ramp: such a surface is always near, and costs nothing there).
    double rootBeyond(std::uint32_t k, double c) const {
        const std::uint32_t i = index_[k];
        const double a = set_.alpha[i];
        if (!(a > 0.0)) return kInf;
        const double L = set_.zb[i] - set_.zf[i];
        return (set_.zb[i] - c) + (a < 1.0 ? L * (1.0 - a) / a : 0.0);
    }

    void addFar(std::uint32_t k, double distance, double sign) {
        const std::uint32_t i = index_[k];
        const bool matte = isMatte(set_.kind[i]);
        double weight[8];
        const double a = set_.alpha[i];
        const double* c = color(i);
        for (std::size_t ch = 0; ch < nc_; ++ch) weight[ch] = matte ? 0.0 : c[ch] / a;
        sc_.far.add(distance, matte ? 0.0 : 1.0, weight, sign);
    }

    void addNear(std::uint32_t k) {
        sc_.isFar[k] = 0;
        sc_.nearSlot[k] = std::uint32_t(sc_.activeNear.size());
        sc_.activeNear.push_back(k);
    }

    void startHard(std::uint32_t k) {
        if (!far_) return;
        const double d = rootBeyond(k, sc_.far.centre);
        if (d >= sc_.far.radius && d < kInf) {
            sc_.isFar[k] = 1;
            addFar(k, d, 1.0);
            sc_.far.reach = std::min(sc_.far.reach, FarRamps::kRatio * d);
        } else {
            addNear(k);
        }
    }

    void retireHard(std::uint32_t k) {
        if (sc_.isFar[k]) {
            addFar(k, rootBeyond(k, sc_.far.centre), -1.0);
            return;
        }
        std::vector<std::uint32_t>& list = sc_.activeNear;
        const std::uint32_t s = sc_.nearSlot[k], last = list.back();
        list[s] = last;
        sc_.nearSlot[last] = s;
        list.pop_back();
    }

    // Splits the active hard surfaces at z0 into near ones (the kNearSurfaces nearest roots, and
    // any within dz / kRatio) and far ones, summed around z0. False (nothing far) when fewer
    // than half of kFarMinSurfaces are far or there are more colours than the weights hold.
    bool buildFar(double z0, double dz) {
        const std::vector<std::uint32_t>& hard = sc_.activeHard;
        if (nc_ > 8 || hard.size() <= kNearSurfaces) return false;
        std::vector<double>& dist = sc_.rootDistance;
        std::vector<double>& order = sc_.distanceOrder;
        dist.resize(hard.size());
        for (std::size_t j = 0; j < hard.size(); ++j) dist[j] = rootBeyond(hard[j], z0);
        order = dist;
        std::nth_element(order.begin(), order.begin() + kNearSurfaces, order.end());
        const double radius = std::max(order[kNearSurfaces], dz / FarRamps::kRatio);
        std::size_t far = 0;
        for (double d : dist) far += d >= radius && d < kInf;
        count(hard.size());
        if (2 * far < kFarMinSurfaces || !(radius < kInf)) return false;
        sc_.isFar.resize(count_);
        sc_.nearSlot.resize(count_);
        sc_.activeNear.clear();
        FarRamps& f = sc_.far;
        f.reset(z0, radius, int(nc_));
        f.reach = kInf;
        for (std::size_t j = 0; j < hard.size(); ++j) {
            const std::uint32_t k = hard[j];
            if (dist[j] >= radius && dist[j] < kInf) {
                sc_.isFar[k] = 1;
                addFar(k, dist[j], 1.0);
                f.reach = std::min(f.reach, FarRamps::kRatio * dist[j]);
            } else {
                addNear(k);
            }
        }
        nearAtSplit_ = sc_.activeNear.size();
        return true;
    }

    // The interval [z0, z1] with the far hard surfaces' product from their sums: with
    // y = (z - c) / radius, their transmittance from z0 is exp(logProduct(y) - logProduct(y0))
    // and their alpha and colour per unit depth rate(row, y) / radius; the near ones as in
    // interval(). Gauss-Legendre over hardIntervalQuadrature()'s panels for the decay rate
    // Lambda = S + the far surfaces' dz sum 1 / (r_j - z0) + the near betas: O(1 + near)
    // a node, whatever the number of far surfaces.
    void farInterval(double z0, double z1) {
        const FarRamps& f = sc_.far;
        const double dz = z1 - z0;
        const double S = std::max(0.0, rate_.value() * dz);
        const std::vector<std::uint32_t>& near = sc_.activeNear;
        std::vector<double>& beta = sc_.beta;
        std::vector<double>& emission = sc_.hardEmission;
        beta.resize(near.size());
        emission.resize(near.size());
        double lambda = S;
        for (std::size_t j = 0; j < near.size(); ++j) {
            const std::uint32_t i = index_[near[j]];
            const double L = set_.zb[i] - set_.zf[i], a = set_.alpha[i];
            const double g = 1.0 - a * (z0 - set_.zf[i]) / L;
            beta[j] = g > 0.0 ? std::min(1.0, a * dz / (L * g)) : 1.0;
            emission[j] = a > 0.0 ? beta[j] / a : dz / L;
            lambda += beta[j];
        }
        const double y0 = (z0 - f.centre) / f.radius, h = dz / f.radius;
        const double log0 = f.logProduct(y0);
        lambda += h * f.rate(0, y0);
        const QuadratureRule rule = quadratureRule(lambda);
        const double width = rule.tEnd / rule.panels;
        const std::size_t nodes = std::size_t(rule.panels) * std::size_t(rule.n);
        count(1 + near.size() + nodes * (2 + near.size()));
        double J0 = 0.0, alpha = 0.0, colour[8] = {};
        for (int p = 0; p < rule.panels; ++p)
            for (int g = 0; g < rule.n; ++g) {
                const double t = (p + rule.x[g]) * width, w = rule.w[g] * width;
                const double y = y0 + t * h;
                double q = std::exp(f.logProduct(y) - log0 - S * t);
                for (double b : beta) q *= 1.0 - b * t;
                J0 += w * q;
                const double wq = w * q;
                alpha += wq * h * f.rate(1, y);
                for (std::size_t ch = 0; ch < nc_; ++ch)
                    colour[ch] += wq * h * f.rate(2 + int(ch), y);
                for (std::size_t j = 0; j < near.size(); ++j) {
                    const std::uint32_t i = index_[near[j]];
                    if (isMatte(set_.kind[i])) continue;
                    const double share = wq / (1.0 - beta[j] * t); // t < 1: never 0
                    alpha += share * beta[j];
                    const double* c = color(i);
                    for (std::size_t ch = 0; ch < nc_; ++ch)
                        colour[ch] += share * c[ch] * emission[j];
                }
            }
        const double T = acc_.T;
        if (!sc_.activeLog.empty()) {
            const double w = T * J0 * dz;
            for (std::size_t ch = 0; ch < nc_; ++ch) colorOut_[ch] += w * colorRate_[ch].value();
            acc_.alpha += w * alphaRate_.value();
        }
        for (std::size_t ch = 0; ch < nc_; ++ch) colorOut_[ch] += T * colour[ch];
        acc_.alpha += T * alpha;
        double keep = std::exp(f.logProduct(y0 + h) - log0 - S);
        for (double b : beta) keep *= 1.0 - b;
        acc_.T *= keep;
    }

    // The interval [z0, z1]: z = z0 + t dz, log samples at the summed rate, hard samples with
    // transmittance 1 - beta_j t.
    void interval(double z0, double z1) {
        if (!out_) {
            // The far sums serve while the interval stays within their reach and few of the
            // surfaces that went through them have left; else they are built anew here.
            FarRamps& f = sc_.far;
            // Surfaces that arrive with their roots nearer than the radius stay near; once
            // they are many (and twice what the split left) the split is made anew, so that
            // each split serves a number of arrivals that grows with the surfaces active.
            if (far_ && (z1 - f.centre > f.reach || f.removed > f.count + kFarMinSurfaces ||
                         (sc_.activeNear.size() > 4 * kNearSurfaces &&
                          sc_.activeNear.size() > 2 * nearAtSplit_)))
                far_ = false;
            if (!far_ && sc_.activeHard.size() > kFarMinSurfaces) far_ = buildFar(z0, z1 - z0);
            if (far_) return farInterval(z0, z1);
        }
        const double dz = z1 - z0;
        const double S = std::max(0.0, rate_.value() * dz);
        const std::vector<std::uint32_t>& hard = sc_.activeHard;
        const int m = int(hard.size());
        std::vector<double>& beta = sc_.beta;
        std::vector<double>& emission = sc_.hardEmission; // per unit of J, times c
        beta.resize(hard.size());
        emission.resize(hard.size());
        for (std::size_t j = 0; j < hard.size(); ++j) {
            const std::uint32_t i = index_[hard[j]];
            // The direct path's arithmetic, so that an opaque surface's last interval gives
            // beta = 1 in both (and nothing behind it gets a share of ~eps).
            const double L = set_.zb[i] - set_.zf[i], a = set_.alpha[i];
            const double g = 1.0 - a * (z0 - set_.zf[i]) / L; // 1 - A_i(z0)
            beta[j] = g > 0.0 ? std::min(1.0, a * dz / (L * g)) : 1.0;
            // Emission per unit of J: (c/a) * beta, or for a == 0 the pure emission c dz / L.
            emission[j] = a > 0.0 ? beta[j] / a : dz / L;
        }
        if (m <= kMaxClosedForm) count(1 + std::uint64_t(m) + std::uint64_t(m) * std::uint64_t(m));
        double J0, keep;
        std::vector<double>& Jj = sc_.hardIntegrals;
        if (m == 0 && S < 1.0 / 32.0) {
            // J0 = (1 - exp(-S)) / S by its series, to a relative 1e-20 here: no exp, no divide;
            // Estrin's scheme keeps the dependency chain short.
            const double* c = kInverseFactorial;
            const double s2 = S * S, s4 = s2 * s2;
            const double series = (c[1] - S * c[2]) + s2 * (c[3] - S * c[4]) +
                                  s4 * ((c[5] - S * c[6]) + s2 * (c[7] - S * c[8]) + s4 * c[9]);
            J0 = series;
            keep = 1.0 - S * J0;
        } else if (m == 0) {
            // One transcendental: exp(-S) = 1 + expm1(-S), exact enough while exp(-S) > 1/2.
            const double em = std::expm1(-S);
            J0 = -em / S;
            keep = S < 0.6931 ? 1.0 + em : std::exp(-S);
        } else if (m <= kMaxClosedForm) {
            Jj.resize(hard.size());
            J0 = hardIntegrals(S, beta.data(), m, Jj.data());
            keep = std::exp(-S);
        } else {
            // O(m) an interval: at most 96 nodes, each visiting the m surfaces twice. Counted as
            // that work, or as the m^2 of the closed form where that is less.
            Jj.resize(hard.size());
            int nodes = 0;
            J0 = hardIntervalQuadrature(S, beta.data(), m, Jj.data(), &nodes);
            count(1 + std::uint64_t(m) + std::uint64_t(m) * std::uint64_t(std::min(m, nodes)));
            keep = std::exp(-S);
        }
        const double T = acc_.T;
        if (!sc_.activeLog.empty()) {
            const double w = T * J0 * dz;
            for (std::size_t ch = 0; ch < nc_; ++ch) colorOut_[ch] += w * colorRate_[ch].value();
            acc_.alpha += w * alphaRate_.value();
            if (out_) integral_.add(w);
        }
        for (std::size_t j = 0; j < hard.size(); ++j) {
            const std::uint32_t k = hard[j], i = index_[k];
            const double b = beta[j];
            keep *= 1.0 - b;
            if (isMatte(set_.kind[i])) continue;
            const double e = emission[j];
            const double* c = color(i);
            for (std::size_t ch = 0; ch < nc_; ++ch) colorOut_[ch] += T * c[ch] * e * Jj[j];
            acc_.alpha += T * b * Jj[j];
            if (out_) {
                for (std::size_t ch = 0; ch < nc_; ++ch)
                    out_->color[k * nc_ + ch] += T * c[ch] * e * Jj[j];
                out_->alpha[k] += T * b * Jj[j];
            }
        }
        acc_.T *= keep;
    }

    const SampleSet& set_;
    const std::uint32_t* index_;
    std::size_t count_, nc_;
    KernelScratch& sc_;
    const SampleContributions* out_;
    double* colorOut_;
    Accum acc_;
    Compensated rate_, alphaRate_, integral_;
    std::vector<Compensated> colorRate_;
    double ratePassed_ = 0.0, colorPassed_ = 0.0; // terms through the sums since they were exact
    bool heap_ = false;                           // ends from the heap, else from the sorted list
    bool far_ = false;            // the far hard surfaces in sc_.far, the others in sc_.activeNear
    std::size_t nearAtSplit_ = 0; // near surfaces when the far sums were built
    std::size_t e_ = 0;           // next of the sorted list
};

} // namespace

CompositeResult compositeSweep(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                               double* colorOut, KernelScratch& sc,
                               const SampleContributions* out) {
    for (int c = 0; c < set.colorCount; ++c) colorOut[c] = 0.0;
    if (out)
        for (std::size_t k = 0; k < count; ++k) {
            out->alpha[k] = 0.0;
            for (int c = 0; c < set.colorCount; ++c)
                out->color[k * std::size_t(set.colorCount) + std::size_t(c)] = 0.0;
        }
    if (count == 0) {
        CompositeResult result;
        result.zNearest = kInf;
        return result;
    }
    return Sweep(set, index, count, sc, out, colorOut).run();
}

} // namespace deep::detail
