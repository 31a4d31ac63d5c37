// The sample limit K by a priority queue (CollapseSearch::Queue; cluster.h states the contract).
//
// Candidates: each sample with its kWindow nearest same-flags samples either side in depth order;
// after a merge, the merged sample's and the pairs the removed one brought within the window.
// The heap is lazy: a candidate scored before the last merge is re-scored when it reaches the top.
//
// A score is exact (the kernel on every subpixel the pair covers, the change of the box-filtered
// pixel as LimitMerger measures it) where that is cheap: subpixels few samples cover keep their
// cover list and composite. Elsewhere it is an estimate of candidate (a, b) -> m over [lo, hi]:
// per subpixel s that a or b covers, with T_s the transmittance of the samples ending before lo
// and W_s the opacity of the others within [lo, hi],
//     change ~ T_s e^-W_s * d  (signed per channel, summed over the subpixels: the box filter
//                               lets opposite changes cancel)
//            + T_s e^-W_s * |d_alpha|  (the colour behind, which differs by subpixel)
//            + T_s (1 - e^-W_s) * moved  (the opacity the merge moves past some depth, which
//                                         hides or uncovers what lies within its range)
// where d is m against a, b or both as stored there. T_s and W_s come from two Fenwick trees per
// subpixel of the samples' optical depths (in Z order and in ZBack order): an estimate costs
// O(64 log n), a merge updates O(64 log n). An alpha of 1 counts as optical depth -log(1e-9).
//
// From K + exactAbove samples down (at least 16) every same-flags pair is a candidate, measured
// exactly (once per class of subpixels with equal cover lists); from K + fullAbove every one is
// re-measured after each merge, as the exact greedy does (effortFor). When no same-flags pair is
// left: volume and hard-surface pairs, with the interpolation that changes the pixel less (as
// LimitMerger).
#include "cluster.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace deep::detail {
namespace {

// The exact phase from K + exactAbove samples (at least 16) down, every candidate re-measured after
// each merge from K + fullAbove (-1: never), and before the exact phase a candidate measured
// exactly when its subpixels hold at most `work` samples in all. Chosen on bench_collapse's dense
// 32x32 input (docs/collapse.md): up to K = 8 a longer exact phase keeps the greedy's error; at
// K = 16 a shorter one with more exact measures before it does, for less time.
struct Effort {
    long exactAbove, fullAbove;
    std::size_t work;
};
Effort effortFor(long k) {
    return k <= 8 ? Effort{12, 4, 128} : Effort{4, -1, 192};
}
constexpr std::size_t kWindow = 2;     // same-flags neighbours each side in depth order
constexpr std::uint32_t kTracked = 24; // before the exact phase: subpixels this few samples cover
                                       // keep their cover list and composite
constexpr std::uint32_t kHitList = 8;  // a merged subpixel keeps its hits' list up to this many
constexpr std::uint32_t kNoList = ~std::uint32_t(0), kTemporary = 0x80000000u;
constexpr double kNegligible = 1e-7; // costs below this are equal (a stored float's rounding)
constexpr double kMaxAlpha = 1.0 - 1e-9;

int lowestBit(Mask m) {
    return __builtin_ctzll(m);
}

bool interacts(double lo1, double hi1, double lo2, double hi2) { // as in cluster_form.cpp
    return !(hi1 <= lo2 || hi2 <= lo1) || (lo1 == lo2 && hi1 == hi2);
}

double opticalDepth(double alpha) {
    return -std::log1p(-std::min(std::max(alpha, 0.0), kMaxAlpha));
}

// Slot i of `in` from a composite (alphas then values) over [zf, zb] with `flags`, as
// KernelInput::set does for a hit.
void setFromComposite(KernelInput& in, const GroupPlan& plan, int alphaCount, std::size_t i,
                      double zf, double zb, Flags flags, const double* v) {
    in.zf[i] = zf;
    in.kind[i] = std::uint8_t(isHardSurface(flags) ? kKindHard : 0);
    for (std::size_t g = 0; g < in.groups.size(); ++g) {
        KernelInput::Group& grp = in.groups[g];
        const double a = plan.alpha[g] >= 0 ? v[plan.alpha[g]] : 0.0;
        grp.alpha[i] = a;
        grp.zb[i] = !isHardSurface(flags) && a >= 1.0 ? zf : zb;
        for (int c = 0; c < grp.colorCount; ++c)
            grp.color[i * std::size_t(grp.colorCount) + std::size_t(c)] =
                v[alphaCount + plan.values[g][std::size_t(c)]];
    }
}

} // namespace

QueueMerger::QueueMerger(const HitLayout& layout, const GroupPlan& plan)
    : layout_(layout), plan_(plan), nout_(layout.outputCount()) {
    mergedSample_.alphaCount = layout.alphaCount;
    mergedSample_.valueCount = layout.valueCount();
    mergedSample_.resize(1);
    for (int c = 0; c < nout_; ++c) {
        const int a =
            c < layout.alphaCount ? c : layout.valueAlpha[std::size_t(c - layout.alphaCount)];
        groupOf_.push_back(a >= 0 ? a : int(plan.alpha.size()) - 1);
    }
    pair_.reset(plan, 2);
}

bool QueueMerger::worse(const Candidate& x, const Candidate& y) {
    const double cx = x.cost < kNegligible ? 0.0 : x.cost, cy = y.cost < kNegligible ? 0.0 : y.cost;
    if (cx != cy) return cx > cy;
    if (x.span != y.span) return x.span > y.span;
    return x.a != y.a ? x.a > y.a : x.b > y.b;
}

bool QueueMerger::before(std::uint32_t a, std::uint32_t b) const {
    const SampleTable& s = *samples_;
    const float za = a == slot_ ? mergedSample_.zf[0] : s.zf[a],
                zb = b == slot_ ? mergedSample_.zf[0] : s.zf[b];
    if (za != zb) return za < zb;
    const float ba = a == slot_ ? mergedSample_.zb[0] : s.zb[a],
                bb = b == slot_ ? mergedSample_.zb[0] : s.zb[b];
    if (ba != bb) return ba < bb;
    return a < b;
}

bool QueueMerger::valid(const Candidate& c) const {
    return alive_[c.a] && alive_[c.b] && version_[c.a] == c.va && version_[c.b] == c.vb;
}

// The trees are interleaved, 64 subpixels a node: one walk serves every subpixel at once.
void QueueMerger::fenwickAdd(std::vector<double>& tree, Mask mask, std::uint32_t slot, double v) {
    double add[kSubpixelCount];
    for (int s = 0; s < kSubpixelCount; ++s) add[s] = (mask >> s) & 1u ? v : 0.0;
    for (std::uint32_t i = slot + 1; i <= n_; i += i & (~i + 1)) {
        double* node = &tree[std::size_t(i - 1) * kSubpixelCount];
        for (int s = 0; s < kSubpixelCount; ++s) node[s] += add[s];
    }
}

void QueueMerger::fenwickSum(const std::vector<double>& tree, std::uint32_t count,
                             double* out) const {
    std::fill_n(out, kSubpixelCount, 0.0);
    for (std::uint32_t i = count; i > 0; i &= i - 1) {
        const double* node = &tree[std::size_t(i - 1) * kSubpixelCount];
        for (int s = 0; s < kSubpixelCount; ++s) out[s] += node[s];
    }
}

void QueueMerger::placeInTrees(std::uint32_t k, double sign) {
    const Mask m = effectiveMask(samples_->mask[k]);
    meter_->add(2 * (1 + std::uint64_t(std::log2(double(n_) + 1.0))));
    fenwickAdd(byZf_, m, zfSlot_[k], sign * tau_[k]);
    fenwickAdd(byZb_, m, zbSlot_[k], sign * tau_[k]);
}

// The merged sample of a and b into mergedSample_, its per-subpixel composites into mergedSub_
// (by subpixel) and their hit lists into mergedHits_. Where the two meet in a subpixel: the
// kernel on their hits while there are few (kHitList); two log volumes in closed form; else the
// kernel on the two composites.
void QueueMerger::buildMerged(ClusterValues& values, std::uint32_t a, std::uint32_t b,
                              Flags flags) {
    const SampleTable& t = *samples_;
    const std::size_t no = std::size_t(nout_), stride = 2 + no;
    const Mask ma = effectiveMask(t.mask[a]), mb = effectiveMask(t.mask[b]);
    meter_->add(std::uint64_t(bitCount(ma | mb)));
    mergedSub_.resize(kSubpixelCount * stride);
    mergedHits_.resize(2 * kSubpixelCount);
    mergedHitPool_.clear();
    const bool logA = !isHardSurface(t.flags[a]), logB = !isHardSurface(t.flags[b]);
    for (Mask bits = ma | mb; bits; bits &= bits - 1) {
        const int s = lowestBit(bits);
        const bool inA = (ma >> s) & 1u, inB = (mb >> s) & 1u;
        double* out = &mergedSub_[std::size_t(s) * stride];
        std::uint32_t* list = &mergedHits_[2 * std::size_t(s)];
        if (!inA || !inB) {
            const std::size_t e = entryIndex(inA ? a : b, s);
            for (std::size_t q = 0; q < stride; ++q) out[q] = subPool_[e * stride + q];
            list[0] = entryHits_[2 * e];
            list[1] = entryHits_[2 * e + 1];
            continue;
        }
        const std::size_t ia = entryIndex(a, s), ib = entryIndex(b, s);
        const double *ea = &subPool_[ia * stride], *eb = &subPool_[ib * stride];
        // The hits of both here, by position (kernel order), while there are few.
        const std::uint32_t atA = entryHits_[2 * ia], atB = entryHits_[2 * ib];
        const std::uint32_t count = entryHits_[2 * ia + 1] + entryHits_[2 * ib + 1];
        const bool listed = atA != kNoList && atB != kNoList && count <= kHitList;
        list[0] = kNoList;
        list[1] = count;
        if (listed) {
            list[0] = kTemporary | std::uint32_t(mergedHitPool_.size());
            const std::uint32_t *pa = &hitPool_[atA], *pb = &hitPool_[atB];
            const std::uint32_t *endA = pa + entryHits_[2 * ia + 1],
                                *endB = pb + entryHits_[2 * ib + 1];
            while (pa != endA || pb != endB) {
                if (pb == endB || (pa != endA && *pa < *pb))
                    mergedHitPool_.push_back(*pa++);
                else if (pa == endA || *pb < *pa)
                    mergedHitPool_.push_back(*pb++);
                else {
                    mergedHitPool_.push_back(*pa++);
                    ++pb;
                }
            }
            list[1] = std::uint32_t(mergedHitPool_.size() - (list[0] & ~kTemporary));
        }
        out[0] = std::min(ea[0], eb[0]);
        out[1] = std::max(ea[1], eb[1]);
        const bool aFirst = ea[0] < eb[0] || (ea[0] == eb[0] && ea[1] <= eb[1]);
        const double *f = aFirst ? ea : eb, *k = aFirst ? eb : ea;
        if (!interacts(ea[0], ea[1], eb[0], eb[1])) { // depth-separated: front over back
            for (std::size_t c = 0; c < no; ++c) {
                const int alpha = plan_.alpha[std::size_t(groupOf_[c])];
                const double fa = alpha >= 0 ? f[2 + std::size_t(alpha)] : 0.0;
                out[2 + c] = f[2 + c] + (1.0 - fa) * k[2 + c];
            }
        } else if (listed && list[1] > 2) { // their hits meet here: composite them
            meter_->add(list[1]);
            values.composite(hits_->kernel, &mergedHitPool_[list[0] & ~kTemporary], list[1],
                             out + 2);
        } else if (logA && logB && twoVolumes(f, k, out + 2)) {
            meter_->add(4);
        } else {
            setFromComposite(pair_, plan_, layout_.alphaCount, 0, f[0], f[1],
                             t.flags[aFirst ? a : b], f + 2);
            setFromComposite(pair_, plan_, layout_.alphaCount, 1, k[0], k[1],
                             t.flags[aFirst ? b : a], k + 2);
            const std::uint32_t both[2] = {0, 1};
            values.composite(pair_, both, 2, out + 2);
        }
    }
    SampleTable& m = mergedSample_;
    m.mask[0] = t.mask[a] == kMaskEmpty && t.mask[b] == kMaskEmpty ? kMaskEmpty : ma | mb;
    m.zf[0] = std::min(t.zf[a], t.zf[b]);
    m.zb[0] = std::max(t.zb[a], t.zb[b]);
    m.flags[0] = flags;
    m.anchor[0] = std::min(t.anchor[a], t.anchor[b]);
    const double covered = bitCount(ma | mb);
    for (std::size_t c = 0; c < no; ++c) {
        double sum = 0.0;
        for (Mask bits = ma | mb; bits; bits &= bits - 1)
            sum += mergedSub_[std::size_t(lowestBit(bits)) * stride + 2 + c];
        const float v = values.stored(int(c), sum / covered);
        if (int(c) < layout_.alphaCount)
            m.alphaAt(0)[c] = v;
        else
            m.valueAt(0)[int(c) - layout_.alphaCount] = v;
    }
}

// Two log volumes in one subpixel, f in front (by front depth), each entry (lo, hi, composite):
// the kernel's model in closed form (per depth interval the densities add and each value is
// emitted in proportion to its sample's density). False where it does not apply (a point, an
// opaque one, colour without alpha), for the kernel.
bool QueueMerger::twoVolumes(const double* f, const double* k, double* out) const {
    if (!(f[1] > f[0]) || !(k[1] > k[0])) return false;
    double cuts[4] = {f[0], std::min(f[1], k[0]), std::max(f[1], k[0]), 0.0};
    cuts[3] = std::max(f[1], k[1]);
    if (k[1] < f[1]) { // k inside f
        cuts[1] = k[0];
        cuts[2] = k[1];
    }
    for (std::size_t g = 0; g < plan_.alpha.size(); ++g) {
        const int ag = plan_.alpha[g];
        const std::vector<int>& vals = plan_.values[g];
        if (ag < 0) { // emission only: the values add
            for (int v : vals) {
                const std::size_t c = 2 + std::size_t(layout_.alphaCount + v);
                out[c - 2] = f[c] + k[c];
            }
            continue;
        }
        const double af = f[2 + ag], ak = k[2 + ag];
        if (!(af < 1.0) || !(ak < 1.0) || af < 0.0 || ak < 0.0) return false;
        const double sf = opticalDepth(af) / (f[1] - f[0]), sk = opticalDepth(ak) / (k[1] - k[0]);
        for (int v : vals) {
            const std::size_t c = 2 + std::size_t(layout_.alphaCount + v);
            if ((af == 0.0 && f[c] != 0.0) || (ak == 0.0 && k[c] != 0.0)) return false;
        }
        double transmitted = 1.0;
        for (int v : vals) out[std::size_t(layout_.alphaCount + v)] = 0.0;
        for (int i = 0; i < 3; ++i) {
            const double lo = cuts[i], hi = cuts[i + 1];
            if (!(hi > lo)) continue;
            const double mid = 0.5 * (lo + hi);
            const double df = mid > f[0] && mid < f[1] ? sf : 0.0,
                         dk = mid > k[0] && mid < k[1] ? sk : 0.0;
            const double density = df + dk;
            if (density <= 0.0) continue;
            const double absorbed = -std::expm1(-density * (hi - lo));
            for (int v : vals) {
                const std::size_t c = 2 + std::size_t(layout_.alphaCount + v);
                const double emitted =
                    (df > 0.0 ? df * f[c] / af : 0.0) + (dk > 0.0 ? dk * k[c] / ak : 0.0);
                out[c - 2] += transmitted * absorbed * emitted / density;
            }
            transmitted *= 1.0 - absorbed;
        }
        out[ag] = 1.0 - transmitted;
    }
    return true;
}

// The parts of an estimate that depend on a and b only: the merged sample, and per case (a alone,
// b alone, both) the pair's own change and alpha in a subpixel.
void QueueMerger::prepare(Candidate& c) {
    const SampleTable& t = *samples_;
    const std::size_t no = std::size_t(nout_);
    combined_.resize(4 * no);
    double* now[3] = {&combined_[0], &combined_[no], &combined_[2 * no]};
    double* merged = &combined_[3 * no];
    for (std::size_t k = 0; k < no; ++k) {
        const int kk = int(k);
        for (int i = 0; i < 2; ++i) {
            const std::uint32_t s = i == 0 ? c.a : c.b;
            now[i][k] =
                kk < layout_.alphaCount ? t.alphaAt(s)[kk] : t.valueAt(s)[kk - layout_.alphaCount];
        }
    }
    // Both: a then b as stored (front over back; where they meet, as coincident volumes with
    // the values shared by alpha).
    const bool aFirst = !before(c.b, c.a);
    const double *f = aFirst ? now[0] : now[1], *k = aFirst ? now[1] : now[0];
    const bool meet = interacts(t.zf[c.a], t.zb[c.a], t.zf[c.b], t.zb[c.b]);
    for (std::size_t ch = 0; ch < no; ++ch) {
        const int ag = plan_.alpha[std::size_t(groupOf_[ch])];
        const double fa = ag >= 0 ? f[ag] : 0.0, ka = ag >= 0 ? k[ag] : 0.0;
        if (!meet || int(ch) < layout_.alphaCount) {
            now[2][ch] = f[ch] + (1.0 - fa) * k[ch];
            continue;
        }
        const double alpha = 1.0 - (1.0 - fa) * (1.0 - ka);
        now[2][ch] = (fa + ka > 0.0 ? alpha / (fa + ka) : 1.0) * (f[ch] + k[ch]);
    }
    // The merged sample's values: the mean over its subpixels of the three cases (the stored
    // samples stand in for their per-subpixel composites).
    const Mask ma = effectiveMask(t.mask[c.a]), mb = effectiveMask(t.mask[c.b]);
    const double nA = bitCount(ma & ~mb), nB = bitCount(mb & ~ma), nAB = bitCount(ma & mb);
    double tauM = 0.0;
    for (std::size_t ch = 0; ch < no; ++ch) {
        merged[ch] = (nA * now[0][ch] + nB * now[1][ch] + nAB * now[2][ch]) / (nA + nB + nAB);
        if (int(ch) < layout_.alphaCount) tauM = std::max(tauM, opticalDepth(merged[ch]));
    }
    // The optical depth the merge moves past any depth (per case): the largest difference of
    // the cumulative optical depth before and after, at the ranges' ends (both one-sided limits).
    const double lo = std::min(t.zf[c.a], t.zf[c.b]), hi = std::max(t.zb[c.a], t.zb[c.b]);
    const double ends[6] = {lo, hi, t.zf[c.a], t.zb[c.a], t.zf[c.b], t.zb[c.b]};
    auto cumulative = [](double tau, double from, double to, double z, bool right) {
        if (to > from) return tau * std::min(1.0, std::max(0.0, (z - from) / (to - from)));
        return z > from || (z == from && right) ? tau : 0.0;
    };
    c.deltaAt = std::uint32_t(deltaPool_.size());
    for (int i = 0; i < 3; ++i) {
        for (std::size_t ch = 0; ch < no; ++ch) deltaPool_.push_back(merged[ch] - now[i][ch]);
        // The merged profile scaled to the optical depth that was there: what crosses a depth.
        const double was = i == 0 ? tau_[c.a] : i == 1 ? tau_[c.b] : tau_[c.a] + tau_[c.b];
        double moved = 0.0;
        if (tauM > 0.0)
            for (double z : ends)
                for (bool right : {false, true}) {
                    double before = 0.0;
                    if (i != 1) before += cumulative(tau_[c.a], t.zf[c.a], t.zb[c.a], z, right);
                    if (i != 0) before += cumulative(tau_[c.b], t.zf[c.b], t.zb[c.b], z, right);
                    moved = std::max(moved, std::fabs(cumulative(was, lo, hi, z, right) - before));
                }
        c.moved[i] = -std::expm1(-moved);
    }
    c.span = hi - lo;
}

void QueueMerger::estimate(Candidate& c) {
    const SampleTable& t = *samples_;
    const double lo = std::min(t.zf[c.a], t.zf[c.b]), hi = std::max(t.zb[c.a], t.zb[c.b]);
    // Slots of the samples ending before lo, and of those starting at or before hi.
    const std::uint32_t ended = std::uint32_t(
        std::lower_bound(zbSorted_.begin(), zbSorted_.end(), float(lo)) - zbSorted_.begin());
    const std::uint32_t started = std::uint32_t(
        std::upper_bound(zfSorted_.begin(), zfSorted_.end(), float(hi)) - zfSorted_.begin());
    const Mask ma = effectiveMask(t.mask[c.a]), mb = effectiveMask(t.mask[c.b]);
    const double tauA = tau_[c.a], tauB = tau_[c.b];
    double front3[3] = {0, 0, 0}, within3[3] = {0, 0, 0};
    double ahead[kSubpixelCount], begun[kSubpixelCount];
    fenwickSum(byZb_, ended, ahead);
    fenwickSum(byZf_, started, begun);
    std::uint64_t bits = 0;
    for (Mask m = ma | mb; m; m &= m - 1, ++bits) {
        const int s = lowestBit(m);
        const bool inA = (ma >> s) & 1u, inB = (mb >> s) & 1u;
        const int k = inA && inB ? 2 : inA ? 0 : 1;
        const double front = ahead[s];
        const double within =
            std::max(0.0, begun[s] - front - (inA ? tauA : 0.0) - (inB ? tauB : 0.0));
        const double transmitted = std::exp(-front), through = std::exp(-front - within);
        front3[k] += through;
        within3[k] += transmitted - through;
    }
    meter_->add(bits + 2 * (1 + std::uint64_t(std::log2(double(n_) + 1.0))));
    // Signed per channel over the subpixels (the box filter lets opposite changes cancel); the
    // alpha change once more, unsigned, for the colour behind it (which differs by subpixel);
    // and what the merge moves past the samples within its range.
    const std::size_t no = std::size_t(nout_);
    const double* d = &deltaPool_[c.deltaAt];
    double largest = 0.0, alphaChange = 0.0;
    for (std::size_t ch = 0; ch < no; ++ch) {
        largest = std::max(largest, std::fabs(front3[0] * d[ch] + front3[1] * d[no + ch] +
                                              front3[2] * d[2 * no + ch]));
        if (int(ch) < layout_.alphaCount)
            alphaChange = std::max(alphaChange, front3[0] * std::fabs(d[ch]) +
                                                    front3[1] * std::fabs(d[no + ch]) +
                                                    front3[2] * std::fabs(d[2 * no + ch]));
    }
    const double sum = largest + alphaChange + within3[0] * c.moved[0] + within3[1] * c.moved[1] +
                       within3[2] * c.moved[2];
    c.cost = sum / kSubpixelCount;
    c.scored = done_;
    c.exact = false;
}

// The exact change of the box-filtered pixel when a and b become the merged sample (`flags`).
double QueueMerger::exactCost(ClusterValues& values, std::uint32_t a, std::uint32_t b,
                              Flags flags) {
    buildMerged(values, a, b, flags);
    kernel_.set(plan_, slot_, mergedSample_.zf[0], mergedSample_.zb[0], flags,
                mergedSample_.alphaAt(0), mergedSample_.valueAt(0), true);
    const SampleTable& t = *samples_;
    const std::size_t no = std::size_t(nout_);
    delta_.assign(no, 0.0);
    after_.resize(no);
    for (Mask bits = effectiveMask(t.mask[a]) | effectiveMask(t.mask[b]); bits; bits &= bits - 1) {
        const int s = lowestBit(bits);
        if (coverClass_[s] != s) continue; // measured at its class's first subpixel
        meter_->add(cover_[s].size());
        if ((stale_ >> s) & 1u) {
            values.composite(kernel_, cover_[s].data(), cover_[s].size(),
                             &result_[std::size_t(s) * no]);
            stale_ &= ~(Mask(1) << s);
        }
        index_.clear();
        bool placed = false;
        for (std::uint32_t k : cover_[s]) {
            if (k == a || k == b) continue;
            if (!placed && before(slot_, k)) {
                index_.push_back(slot_);
                placed = true;
            }
            index_.push_back(k);
        }
        if (!placed) index_.push_back(slot_);
        values.composite(kernel_, index_.data(), index_.size(), after_.data());
        const double* now = &result_[std::size_t(s) * no];
        for (std::size_t c = 0; c < no; ++c) delta_[c] += classSize_[s] * (after_[c] - now[c]);
    }
    double cost = 0.0;
    for (double d : delta_) cost = std::max(cost, std::fabs(d));
    return cost / kSubpixelCount;
}

void QueueMerger::measure(ClusterValues& values, Candidate& c) {
    const SampleTable& t = *samples_;
    const Flags fa = t.flags[c.a], fb = t.flags[c.b];
    if (fa == fb) {
        c.cost = exactCost(values, c.a, c.b, fa);
        c.hard = isHardSurface(fa);
    } else {
        const double hard = exactCost(values, c.a, c.b, fa | kFlagHardSurface);
        const double log = exactCost(values, c.a, c.b, fa & ~kFlagHardSurface);
        c.hard = hard <= log;
        c.cost = c.hard ? hard : log;
    }
    c.span = double(std::max(t.zb[c.a], t.zb[c.b])) - double(std::min(t.zf[c.a], t.zf[c.b]));
    c.scored = done_;
    c.exact = true;
}

void QueueMerger::push(ClusterValues& values, std::uint32_t a, std::uint32_t b) {
    if (a == b) return;
    Candidate c{};
    c.a = std::min(a, b);
    c.b = std::max(a, b);
    c.va = version_[c.a];
    c.vb = version_[c.b];
    const Flags flags = samples_->flags[c.a];
    if (exactPhase_ || tracked(c)) {
        measure(values, c);
    } else if (flags == samples_->flags[c.b]) {
        prepare(c);
        estimate(c);
    } else {
        measure(values, c); // volume with hard surface: the exact phase only
    }
    heap_.push_back(c);
    std::push_heap(heap_.begin(), heap_.end(), worse);
}

// Sample order_[position] with its kWindow nearest same-flags samples either side.
void QueueMerger::pushAround(ClusterValues& values, std::size_t position) {
    const SampleTable& t = *samples_;
    const std::uint32_t k = order_[position];
    for (int dir : {-1, 1}) {
        std::size_t taken = 0;
        for (std::ptrdiff_t i = std::ptrdiff_t(position) + dir;
             i >= 0 && i < std::ptrdiff_t(order_.size()) && taken < kWindow; i += dir) {
            const std::uint32_t j = order_[std::size_t(i)];
            meter_->add(1);
            if (t.flags[j] != t.flags[k]) continue;
            ++taken;
            push(values, k, j);
        }
    }
}

// Cover lists of every subpixel (alive samples in depth order), their classes and composites.
void QueueMerger::refreshSubpixels(ClusterValues& values) {
    const SampleTable& t = *samples_;
    for (auto& c : cover_) c.clear();
    for (std::uint32_t k : order_)
        for (Mask b = effectiveMask(t.mask[k]); b; b &= b - 1) cover_[lowestBit(b)].push_back(k);
    const std::size_t no = std::size_t(nout_);
    result_.resize(kSubpixelCount * no);
    trackedMask_ = kMaskFull;
    stale_ = 0;
    for (int s = 0; s < kSubpixelCount; ++s) {
        meter_->add(cover_[s].size() + 1);
        coverClass_[s] = std::uint8_t(s);
        classSize_[s] = 0;
        for (int r = 0; r < s; ++r)
            if (coverClass_[r] == r && cover_[r] == cover_[s]) {
                coverClass_[s] = std::uint8_t(r);
                break;
            }
        ++classSize_[coverClass_[s]];
        if (coverClass_[s] == s && !cover_[s].empty())
            values.composite(kernel_, cover_[s].data(), cover_[s].size(),
                             &result_[std::size_t(s) * no]);
    }
}

// The exact phase: every same-flags pair (or, `mixed`, every volume and hard-surface pair).
void QueueMerger::enterExact(ClusterValues& values, bool mixed) {
    exactPhase_ = true;
    refreshSubpixels(values);
    heap_.clear();
    deltaPool_.clear();
    const SampleTable& t = *samples_;
    for (std::size_t i = 0; i < order_.size(); ++i)
        for (std::size_t j = i + 1; j < order_.size(); ++j) {
            const Flags fi = t.flags[order_[i]], fj = t.flags[order_[j]];
            meter_->add(1);
            if (mixed ? (fi ^ fj) == kFlagHardSurface : fi == fj)
                push(values, order_[i], order_[j]);
        }
}

bool QueueMerger::tracked(const Candidate& c) const {
    const Mask m = effectiveMask(samples_->mask[c.a]) | effectiveMask(samples_->mask[c.b]);
    if (m & ~trackedMask_) return false;
    if (uniform_) return cover_[0].size() <= exactWork_;
    std::size_t work = 0;
    for (Mask bits = m; bits; bits &= bits - 1) work += cover_[lowestBit(bits)].size();
    return work <= exactWork_;
}

// Before the exact phase, subpixels covered by few samples keep their cover list and composite,
// so candidates within them are measured exactly; a subpixel joins once its count falls to
// kTracked (counts never grow). After a merges b: a and b are replaced there by the merged a.
void QueueMerger::track(Mask oldA, Mask oldB, std::uint32_t a, std::uint32_t b) {
    const SampleTable& t = *samples_;
    auto less = [&](std::uint32_t x, std::uint32_t y) { return before(x, y); };
    const Mask visit = uniform_ ? Mask(1) : oldA | oldB; // one class: subpixel 0 stands for all
    for (Mask bits = visit; bits; bits &= bits - 1) {
        const int s = lowestBit(bits);
        if ((oldA & oldB) >> s & 1u) --coverCount_[s];
        std::vector<std::uint32_t>& list = cover_[s];
        if (uniform_ ? trackedMask_ != 0 : ((trackedMask_ >> s) & 1u)) {
            meter_->add(list.size());
            list.erase(std::remove_if(list.begin(), list.end(),
                                      [&](std::uint32_t k) { return k == a || k == b; }),
                       list.end());
            list.insert(std::lower_bound(list.begin(), list.end(), a, less), a);
        } else if (coverCount_[s] <= (uniform_ ? trackedLimit() : kTracked)) {
            meter_->add(order_.size());
            list.clear();
            for (std::uint32_t k : order_)
                if ((effectiveMask(t.mask[k]) >> s) & 1u) list.push_back(k);
            trackedMask_ |= uniform_ ? kMaskFull : Mask(1) << s;
        } else {
            continue;
        }
        stale_ |= Mask(1) << s; // composited when an exact measure needs it
    }
}

void QueueMerger::accept(ClusterValues& values, const Candidate& c) {
    SampleTable& t = *samples_;
    const std::uint32_t a = c.a, b = c.b;
    const Flags fa = t.flags[a];
    const Flags flags = fa == t.flags[b] ? fa
                        : c.hard         ? fa | kFlagHardSurface
                                         : fa & ~kFlagHardSurface;
    buildMerged(values, a, b, flags);
    const Mask oldA = effectiveMask(t.mask[a]), oldB = effectiveMask(t.mask[b]);
    placeInTrees(a, -1.0);
    placeInTrees(b, -1.0);
    auto less = [&](std::uint32_t x, std::uint32_t y) { return before(x, y); };
    // The sample after the later of the two in depth order: where the gap opens.
    const bool aLater = before(b, a);
    const std::uint32_t later = aLater ? a : b;
    auto at = std::lower_bound(order_.begin(), order_.end(), later, less);
    const bool hasNext = at + 1 != order_.end();
    const std::uint32_t next = hasNext ? *(at + 1) : 0;
    order_.erase(at);
    order_.erase(std::lower_bound(order_.begin(), order_.end(), aLater ? b : a, less));
    meter_->add(2 * (1 + std::uint64_t(std::log2(double(order_.size()) + 1.0))));

    const std::size_t stride = 2 + std::size_t(nout_);
    const std::uint32_t base = std::uint32_t(hitPool_.size());
    for (Mask bits = effectiveMask(mergedSample_.mask[0]); bits; bits &= bits - 1) {
        const int s = lowestBit(bits);
        const std::size_t e = entryIndex(a, s);
        for (std::size_t q = 0; q < stride; ++q)
            subPool_[e * stride + q] = mergedSub_[std::size_t(s) * stride + q];
        const std::uint32_t list = mergedHits_[2 * std::size_t(s)];
        entryHits_[2 * e] =
            list != kNoList && (list & kTemporary) ? base + (list & ~kTemporary) : list;
        entryHits_[2 * e + 1] = mergedHits_[2 * std::size_t(s) + 1];
    }
    hitPool_.insert(hitPool_.end(), mergedHitPool_.begin(), mergedHitPool_.end());
    if (t.zf[b] < t.zf[a]) zfSlot_[a] = zfSlot_[b];
    if (t.zb[b] > t.zb[a]) zbSlot_[a] = zbSlot_[b];
    t.copy(a, mergedSample_, 0);
    alive_[b] = 0;
    ++version_[a];
    ++version_[b];
    double alpha = 0.0;
    for (int k = 0; k < layout_.alphaCount; ++k) alpha = std::max(alpha, double(t.alphaAt(a)[k]));
    tau_[a] = opticalDepth(alpha);
    placeInTrees(a, 1.0);
    kernel_.set(plan_, a, t.zf[a], t.zb[a], t.flags[a], t.alphaAt(a), t.valueAt(a), true);
    const std::size_t position = std::size_t(
        order_.insert(std::lower_bound(order_.begin(), order_.end(), a, less), a) - order_.begin());
    ++done_;

    if (exactPhase_) {
        refreshSubpixels(values);
        for (std::uint32_t k : order_) {
            meter_->add(1);
            if (t.flags[k] == t.flags[a]) push(values, a, k);
        }
        if (order_.size() <= fullFrom_) {
            std::vector<Candidate> keep;
            for (Candidate& c2 : heap_)
                if (valid(c2)) {
                    measure(values, c2);
                    keep.push_back(c2);
                }
            heap_ = keep;
            std::make_heap(heap_.begin(), heap_.end(), worse);
        }
        return;
    }
    track(oldA, oldB, a, b);
    pushAround(values, position);
    if (!hasNext) return;
    // Pairs across the gap that the removal brought within the window: the i-th same-flags
    // sample before it with the (kWindow + 1 - i)-th after it.
    const Flags f = t.flags[a];
    const std::size_t gap =
        std::size_t(std::lower_bound(order_.begin(), order_.end(), next, less) - order_.begin());
    std::uint32_t ahead[16], behind[16];
    std::size_t na = 0, nb = 0;
    for (std::size_t i = gap; i-- > 0 && na < kWindow;) {
        meter_->add(1);
        if (t.flags[order_[i]] == f) ahead[na++] = order_[i];
    }
    for (std::size_t i = gap; i < order_.size() && nb < kWindow; ++i) {
        meter_->add(1);
        if (t.flags[order_[i]] == f) behind[nb++] = order_[i];
    }
    for (std::size_t i = 1; i <= na; ++i) {
        const std::size_t j = kWindow + 1 - i;
        if (j > nb) continue;
        const std::uint32_t x = ahead[i - 1], y = behind[j - 1];
        if (x != a && y != a) push(values, x, y);
    }
}

double QueueMerger::merge(ClusterValues& values, const OrderedHits& hits, ClusterList& clusters,
                          SampleTable& samples, long limit, std::uint64_t& merges,
                          WorkMeter& meter) {
    samples_ = &samples;
    meter_ = &meter;
    const std::uint32_t n = std::uint32_t(samples.size());
    n_ = n;
    slot_ = n;
    done_ = 0;
    exactPhase_ = false;
    alive_.assign(n, 1);
    version_.assign(n, 0);
    kernel_.reset(plan_, n + 1);
    for (std::size_t k = 0; k < n; ++k)
        kernel_.set(plan_, k, samples.zf[k], samples.zb[k], samples.flags[k], samples.alphaAt(k),
                    samples.valueAt(k), true);
    hits_ = &hits;
    const std::size_t stride = 2 + std::size_t(nout_);
    subPool_.ensure(std::size_t(n) * kSubpixelCount * stride);
    entryHits_.ensure(std::size_t(n) * kSubpixelCount * 2);
    hitPool_.clear();
    for (std::uint32_t k = 0; k < n; ++k) {
        entries_.clear();
        values.subpixels(hits, clusters.members(k), clusters.clusters[k].count, entries_);
        // Each covered subpixel's composite and hits (members are by position, so the lists are).
        const Member* members = clusters.members(k);
        const std::uint32_t count = clusters.clusters[k].count;
        Mask covered = 0;
        for (std::uint32_t q = 0; q < count; ++q) covered |= members[q].mask;
        std::size_t rank = 0;
        for (Mask bits = covered; bits; bits &= bits - 1, ++rank) {
            const int s = lowestBit(bits);
            const std::size_t e = entryIndex(k, s);
            std::copy_n(&entries_[rank * stride], stride, &subPool_[e * stride]);
            entryHits_[2 * e] = std::uint32_t(hitPool_.size());
            for (std::uint32_t q = 0; q < count; ++q)
                if ((members[q].mask >> s) & 1u) hitPool_.push_back(members[q].position);
            entryHits_[2 * e + 1] = std::uint32_t(hitPool_.size()) - entryHits_[2 * e];
        }
        meter_->add(std::uint64_t(count) * std::uint64_t(bitCount(covered)));
    }
    meter_->add(std::uint64_t(n) * kSubpixelCount);
    tau_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        double alpha = 0.0;
        for (int c = 0; c < layout_.alphaCount; ++c)
            alpha = std::max(alpha, double(samples.alphaAt(k)[c]));
        tau_[k] = opticalDepth(alpha);
    }
    // Slots in Z order and in ZBack order; the trees built in linear time.
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0u);
    zfSlot_.resize(n);
    zbSlot_.resize(n);
    zfSorted_.resize(n);
    zbSorted_.resize(n);
    std::sort(order_.begin(), order_.end(), [&](std::uint32_t x, std::uint32_t y) {
        return samples.zb[x] < samples.zb[y] || (samples.zb[x] == samples.zb[y] && x < y);
    });
    for (std::uint32_t i = 0; i < n; ++i) {
        zbSlot_[order_[i]] = i;
        zbSorted_[i] = samples.zb[order_[i]];
    }
    std::sort(order_.begin(), order_.end(),
              [&](std::uint32_t x, std::uint32_t y) { return before(x, y); });
    for (std::uint32_t i = 0; i < n; ++i) {
        zfSlot_[order_[i]] = i;
        zfSorted_[i] = samples.zf[order_[i]];
    }
    byZf_.assign(std::size_t(kSubpixelCount) * n, 0.0);
    byZb_.assign(std::size_t(kSubpixelCount) * n, 0.0);
    for (std::uint32_t k = 0; k < n; ++k)
        for (Mask b = effectiveMask(samples.mask[k]); b; b &= b - 1) {
            const std::size_t s = std::size_t(lowestBit(b));
            byZf_[std::size_t(zfSlot_[k]) * kSubpixelCount + s] = tau_[k];
            byZb_[std::size_t(zbSlot_[k]) * kSubpixelCount + s] = tau_[k];
        }
    for (std::uint32_t i = 1; i <= n; ++i) { // linear-time build
        const std::uint32_t up = i + (i & (~i + 1));
        if (up > n) continue;
        for (std::size_t s = 0; s < kSubpixelCount; ++s) {
            byZf_[std::size_t(up - 1) * kSubpixelCount + s] +=
                byZf_[std::size_t(i - 1) * kSubpixelCount + s];
            byZb_[std::size_t(up - 1) * kSubpixelCount + s] +=
                byZb_[std::size_t(i - 1) * kSubpixelCount + s];
        }
    }

    heap_.clear();
    deltaPool_.clear();
    heap_.reserve(4 * std::size_t(n) + 64);
    deltaPool_.reserve((4 * std::size_t(n) + 64) * 3 * std::size_t(nout_));
    std::size_t aliveCount = n;
    const Effort effort = effortFor(limit);
    exactFrom_ = std::size_t(std::max(16L, limit + effort.exactAbove));
    fullFrom_ = effort.fullAbove < 0 ? 0 : std::size_t(std::max(0L, limit + effort.fullAbove));
    exactWork_ = effort.work;
    // The subpixels few samples cover, tracked for exact measures (every subpixel its own class;
    // when every sample covers the whole pixel, one class, kept at subpixel 0).
    uniform_ = true;
    for (std::uint32_t k = 0; k < n && uniform_; ++k)
        uniform_ = effectiveMask(samples.mask[k]) == kMaskFull;
    result_.resize(kSubpixelCount * std::size_t(nout_));
    trackedMask_ = 0;
    for (int s = 0; s < kSubpixelCount; ++s) {
        coverCount_[s] = 0;
        cover_[s].clear();
        coverClass_[s] = std::uint8_t(uniform_ ? 0 : s);
        classSize_[s] = uniform_ ? (s == 0 ? kSubpixelCount : 0) : 1;
    }
    for (std::uint32_t k = 0; k < n; ++k)
        for (Mask b = effectiveMask(samples.mask[k]); b; b &= b - 1) ++coverCount_[lowestBit(b)];
    if (uniform_) {
        if (coverCount_[0] <= trackedLimit()) trackedMask_ = kMaskFull;
        if (trackedMask_) cover_[0] = order_;
    } else {
        for (int s = 0; s < kSubpixelCount; ++s)
            if (coverCount_[s] <= kTracked) trackedMask_ |= Mask(1) << s;
        for (std::uint32_t k : order_)
            for (Mask b = effectiveMask(samples.mask[k]) & trackedMask_; b; b &= b - 1)
                cover_[lowestBit(b)].push_back(k);
    }
    stale_ = trackedMask_;
    if (aliveCount > exactFrom_) {
        // Each sample with its kWindow next same-flags samples.
        for (std::size_t i = 0; i < order_.size(); ++i) {
            std::size_t taken = 0;
            for (std::size_t j = i + 1; j < order_.size() && taken < kWindow; ++j) {
                meter_->add(1);
                if (samples.flags[order_[j]] != samples.flags[order_[i]]) continue;
                ++taken;
                push(values, order_[i], order_[j]);
            }
        }
    }
    double total = 0.0;
    bool triedMixed = false;
    while (long(aliveCount) > limit) {
        if (!exactPhase_ && aliveCount <= exactFrom_) enterExact(values, false);
        if (heap_.empty()) {
            if (!exactPhase_) {
                enterExact(values, false);
                continue;
            }
            if (triedMixed) break;
            triedMixed = true;
            enterExact(values, true);
            continue;
        }
        meter_->add(1);
        std::pop_heap(heap_.begin(), heap_.end(), worse);
        Candidate c = heap_.back();
        heap_.pop_back();
        if (!valid(c)) continue;
        const bool fresh = c.scored == done_ && (!exactPhase_ || c.exact);
        if (!fresh) {
            if (exactPhase_ || tracked(c))
                measure(values, c);
            else
                estimate(c);
            heap_.push_back(c);
            std::push_heap(heap_.begin(), heap_.end(), worse);
            continue;
        }
        total += c.cost;
        accept(values, c);
        ++merges;
        --aliveCount;
        triedMixed = false;
    }

    // Drop the merged-away samples, keeping the order of the rest.
    std::size_t w = 0;
    for (std::size_t k = 0; k < n; ++k) {
        if (!alive_[k]) continue;
        clusters.clusters[w] = clusters.clusters[k];
        samples.copy(w, samples, k);
        ++w;
    }
    clusters.clusters.resize(w);
    samples.resize(w);
    return total;
}

} // namespace deep::detail
