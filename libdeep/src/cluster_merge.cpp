// The sample limit K: greedy merges, cheapest change of the flattened pixel first.
//
// State: every sample's kernel form and per-subpixel composites, and per subpixel the samples
// covering it in depth order with their current composite. A candidate pair is measured by
// building the merged sample (its composite in a subpixel is the "over" of the two samples'
// composites there when they do not meet in depth, which is exact since their hits there are
// depth-separated; else the kernel on their hits), putting it in place of the two in every
// subpixel they cover, and taking the largest change over the channels of the box-filtered
// pixel. In a layered subpixel (samples pairwise apart in depth) that change is computed from the
// transmittance in front and the composite behind, which is what the kernel computes there; where
// samples meet, the kernel composites the subpixel. A measure stays valid until a merge changes
// one of the subpixels it covers.
//
// Two phases. While more than kExactBelow samples are left (hundreds, when clustering with
// tolerance 0 leaves every hit alone), a lazy greedy: a heap of candidates (same flags, within
// kLazyWindow places in depth order), each measured when made; the top is re-measured if a merge
// touched it since, and merged only once its measure is current. Then the exact greedy: every
// pair (within kWindow places beyond kAllPairsUpTo samples) is a candidate, every candidate a
// merge touched is re-measured, and the cheapest is merged.
#include "cluster.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace deep::detail {
namespace {

constexpr std::size_t kAllPairsUpTo = 32; // a class this small: every pair is a candidate
constexpr std::size_t kWindow = 8;        // else: pairs within this many places in depth order
constexpr std::size_t kExactBelow = 16;   // the exact greedy from this many samples down
constexpr std::size_t kLazyWindow = 4;    // lazy phase: pairs within this many places

// Heap order: the cheapest on top; ties by the tie measure, then the earlier pair.
bool worse(double costA, double tieA, std::uint32_t aA, std::uint32_t bA, double costB, double tieB,
           std::uint32_t aB, std::uint32_t bB) {
    if (costA != costB) return costA > costB;
    if (tieA != tieB) return tieA > tieB;
    return aA != aB ? aA > aB : bA > bB;
}

int lowestBit(Mask m) {
    return __builtin_ctzll(m);
}

bool interacts(double lo1, double hi1, double lo2, double hi2) { // as in cluster_form.cpp
    return !(hi1 <= lo2 || hi2 <= lo1) || (lo1 == lo2 && hi1 == hi2);
}

} // namespace

LimitMerger::LimitMerger(const HitLayout& layout, const GroupPlan& plan)
    : layout_(layout), plan_(plan), nout_(layout.outputCount()) {
    mergedSample_.alphaCount = layout.alphaCount;
    mergedSample_.valueCount = layout.valueCount();
    mergedSample_.resize(1);
    for (int c = 0; c < nout_; ++c) {
        const int a =
            c < layout.alphaCount ? c : layout.valueAlpha[std::size_t(c - layout.alphaCount)];
        groupOf_.push_back(a >= 0 ? a : int(plan.alpha.size()) - 1);
    }
}

// Depth order of samples (the kernel wants ascending (Z, ZBack)); slot_ is the merged candidate.
bool LimitMerger::before(std::uint32_t a, std::uint32_t b) const {
    const SampleTable& s = *samples_;
    const float za = a == slot_ ? mergedSample_.zf[0] : s.zf[a],
                zb = b == slot_ ? mergedSample_.zf[0] : s.zf[b];
    if (za != zb) return za < zb;
    const float ba = a == slot_ ? mergedSample_.zb[0] : s.zb[a],
                bb = b == slot_ ? mergedSample_.zb[0] : s.zb[b];
    if (ba != bb) return ba < bb;
    return a < b;
}

// The composite of index_ (one subpixel's samples), shared by subpixels that see the same list.
const double* LimitMerger::lookup(std::size_t& seen) {
    meter_->add(index_.size() + seen);
    std::uint64_t h = 0xCBF29CE484222325ULL;
    for (std::uint32_t k : index_) h = (h ^ k) * 0x100000001B3ULL;
    for (std::size_t j = 0; j < seen; ++j)
        if (seenHash_[j] == h && seenLists_[j] == index_)
            return &seenResults_[j * std::size_t(nout_)];
    if (seenLists_.size() <= seen) {
        seenLists_.resize(seen + 1);
        seenHash_.resize(seen + 1);
    }
    seenLists_[seen] = index_;
    seenHash_[seen] = h;
    seenResults_.resize((seen + 1) * std::size_t(nout_));
    return &seenResults_[seen++ * std::size_t(nout_)]; // caller fills it
}

const double* LimitMerger::subpixelEntry(std::uint32_t k, int s) const {
    const std::size_t stride = 2 + std::size_t(nout_);
    const Mask mask = effectiveMask(k == slot_ ? mergedSample_.mask[0] : samples_->mask[k]);
    const std::size_t rank = std::size_t(bitCount(mask & ((Mask(1) << s) - 1)));
    return k == slot_ ? &mergedSub_[rank * stride] : &subPool_[subBegin_[k] + rank * stride];
}

void LimitMerger::rebuildSubpixel(ClusterValues& values, int s) {
    const SampleTable& t = *samples_;
    const std::vector<std::uint32_t>& list = cover_[s];
    const std::size_t n = list.size(), ng = plan_.alpha.size(), no = std::size_t(nout_);
    meter_->add(n + 1);
    bool layered = true;
    for (std::size_t q = 1; q < n && layered; ++q)
        layered = !interacts(t.zf[list[q - 1]], t.zb[list[q - 1]], t.zf[list[q]], t.zb[list[q]]);
    layered_[s] = layered;
    std::uint32_t* rank = &rank_[std::size_t(s) * rankStride_];
    for (std::size_t q = 0; q < n; ++q) rank[list[q]] = std::uint32_t(q);
    double* res = &result_[std::size_t(s) * no];
    if (!layered) {
        index_ = list;
        values.composite(kernel_, index_.data(), n, res);
        return;
    }
    std::vector<double>& front = front_[s];
    std::vector<double>& back = back_[s];
    front.assign((n + 1) * ng, 1.0);
    back.assign((n + 1) * no, 0.0);
    auto absorbed = [&](std::uint32_t k, std::size_t g) {
        return plan_.alpha[g] >= 0 ? double(t.alphaAt(k)[plan_.alpha[g]]) : 0.0;
    };
    for (std::size_t q = 0; q < n; ++q)
        for (std::size_t g = 0; g < ng; ++g)
            front[(q + 1) * ng + g] = front[q * ng + g] * (1.0 - absorbed(list[q], g));
    for (std::size_t q = n; q-- > 0;) {
        const std::uint32_t k = list[q];
        const bool matte = isMatte(t.flags[k]);
        for (std::size_t c = 0; c < no; ++c) {
            const int cc = int(c);
            const double emitted = matte ? 0.0
                                   : cc < layout_.alphaCount
                                       ? t.alphaAt(k)[cc]
                                       : t.valueAt(k)[cc - layout_.alphaCount];
            back[q * no + c] =
                emitted + (1.0 - absorbed(k, std::size_t(groupOf_[c]))) * back[(q + 1) * no + c];
        }
    }
    std::copy_n(back.begin(), no, res);
}

// Classes of subpixels with equal cover lists, then the state of every class's first subpixel
// where it is out of date (the other members are read through it).
void LimitMerger::classifySubpixels(ClusterValues& values) {
    for (int s = 0; s < kSubpixelCount; ++s) {
        if (!stale_[s]) continue;
        std::uint64_t hash = 0xCBF29CE484222325ULL;
        for (std::uint32_t k : cover_[s]) hash = (hash ^ k) * 0x100000001B3ULL;
        coverHash_[s] = hash;
        meter_->add(cover_[s].size() + 1);
    }
    for (int s = 0; s < kSubpixelCount; ++s) {
        coverClass_[s] = std::uint8_t(s);
        for (int r = 0; r < s; ++r) {
            if (coverClass_[r] != r || coverHash_[r] != coverHash_[s]) continue;
            meter_->add(cover_[s].size());
            if (cover_[r] != cover_[s]) continue;
            coverClass_[s] = std::uint8_t(r);
            break;
        }
    }
    for (int s = 0; s < kSubpixelCount; ++s)
        if (coverClass_[s] == s && stale_[s]) {
            rebuildSubpixel(values, s);
            stale_[s] = false;
        }
}

// The change of layered subpixel s when a and b become the merged sample, from the transmittance
// in front and the composite behind; false when the merged sample would meet another sample there
// (or a and b are not neighbours there), for the kernel to handle.
bool LimitMerger::layeredChange(int s, std::uint32_t a, std::uint32_t b, Flags flags,
                                double* delta) const {
    const SampleTable& t = *samples_;
    const std::vector<std::uint32_t>& list = cover_[s];
    const std::ptrdiff_t n = std::ptrdiff_t(list.size());
    // Positions of a and b in the list (the first and the last of them), from the ranks that
    // rebuildSubpixel keeps: no scan of the list.
    const bool inA = (effectiveMask(t.mask[a]) >> s) & 1u,
               inB = (effectiveMask(t.mask[b]) >> s) & 1u;
    if (!inA && !inB) return false;
    const int r = coverClass_[s]; // the state of s is that of its class's first subpixel
    const std::uint32_t* rank = &rank_[std::size_t(r) * rankStride_];
    const std::ptrdiff_t ra = inA ? std::ptrdiff_t(rank[a]) : -1,
                         rb = inB ? std::ptrdiff_t(rank[b]) : -1;
    const std::ptrdiff_t i = !inA ? rb : !inB ? ra : std::min(ra, rb), j = std::max(ra, rb);
    if (inA && inB && j != i + 1) return false;
    const double lo = mergedSample_.zf[0], hi = mergedSample_.zb[0];
    std::uint64_t visited = 1;
    for (std::ptrdiff_t q = i - 1; q >= 0; --q, ++visited) {
        const std::uint32_t k = list[std::size_t(q)];
        if (interacts(lo, hi, t.zf[k], t.zb[k])) {
            meter_->add(visited);
            return false;
        }
        if (t.zb[k] <= lo) break;
    }
    for (std::ptrdiff_t q = j + 1; q < n; ++q, ++visited) {
        const std::uint32_t k = list[std::size_t(q)];
        if (interacts(lo, hi, t.zf[k], t.zb[k])) {
            meter_->add(visited);
            return false;
        }
        if (t.zf[k] >= hi) break;
    }
    meter_->add(visited);
    const std::size_t ng = plan_.alpha.size(), no = std::size_t(nout_);
    const std::vector<double>& front = front_[r];
    const std::vector<double>& back = back_[r];
    const bool matte = isMatte(flags);
    for (std::size_t c = 0; c < no; ++c) {
        const int cc = int(c);
        const std::size_t g = std::size_t(groupOf_[c]);
        const double absorbed =
            plan_.alpha[g] >= 0 ? double(mergedSample_.alphaAt(0)[plan_.alpha[g]]) : 0.0;
        const double emitted = matte ? 0.0
                               : cc < layout_.alphaCount
                                   ? mergedSample_.alphaAt(0)[cc]
                                   : mergedSample_.valueAt(0)[cc - layout_.alphaCount];
        delta[c] = front[std::size_t(i) * ng + g] *
                   (emitted + (1.0 - absorbed) * back[std::size_t(j + 1) * no + c] -
                    back[std::size_t(i) * no + c]);
    }
    return true;
}

// The merged sample of a and b: per-subpixel composites into mergedSub_, stored values (their
// mean, rounded) into mergedSample_.
void LimitMerger::buildMerged(const OrderedHits& hits, ClusterValues& values,
                              const ClusterList& clusters, std::uint32_t a, std::uint32_t b,
                              Flags flags) {
    const SampleTable& t = *samples_;
    const std::size_t no = std::size_t(nout_), stride = 2 + no;
    const Mask ma = effectiveMask(t.mask[a]), mb = effectiveMask(t.mask[b]);
    mergedSub_.clear();
    meter_->add(std::uint64_t(bitCount(ma | mb)));
    for (Mask bits = ma | mb; bits; bits &= bits - 1) {
        const int s = lowestBit(bits);
        const bool inA = (ma >> s) & 1u, inB = (mb >> s) & 1u;
        if (!inA || !inB) {
            const double* e = subpixelEntry(inA ? a : b, s);
            mergedSub_.insert(mergedSub_.end(), e, e + stride);
            continue;
        }
        const double *ea = subpixelEntry(a, s), *eb = subpixelEntry(b, s);
        const std::size_t at = mergedSub_.size();
        mergedSub_.resize(at + stride);
        double* out = &mergedSub_[at];
        out[0] = std::min(ea[0], eb[0]);
        out[1] = std::max(ea[1], eb[1]);
        if (!interacts(ea[0], ea[1], eb[0], eb[1])) { // depth-separated: front over back
            const bool aFirst = ea[1] <= eb[0];
            const double *f = aFirst ? ea : eb, *k = aFirst ? eb : ea;
            for (std::size_t c = 0; c < no; ++c) {
                const int alpha = plan_.alpha[std::size_t(groupOf_[c])];
                const double fa = alpha >= 0 ? f[2 + std::size_t(alpha)] : 0.0;
                out[2 + c] = f[2 + c] + (1.0 - fa) * k[2 + c];
            }
        } else { // their hits meet here: composite them
            meter_->add(clusters.clusters[a].count + clusters.clusters[b].count);
            index_.clear();
            for (std::uint32_t cl : {a, b}) {
                const Member* m = clusters.members(cl);
                for (std::uint32_t q = 0; q < clusters.clusters[cl].count; ++q)
                    if ((m[q].mask >> s) & 1u) index_.push_back(m[q].position);
            }
            std::sort(index_.begin(), index_.end());
            index_.erase(std::unique(index_.begin(), index_.end()), index_.end());
            values.composite(hits.kernel, index_.data(), index_.size(), out + 2);
        }
    }
    SampleTable& m = mergedSample_;
    m.mask[0] = t.mask[a] == kMaskEmpty && t.mask[b] == kMaskEmpty ? kMaskEmpty : ma | mb;
    m.zf[0] = std::min(t.zf[a], t.zf[b]);
    m.zb[0] = std::max(t.zb[a], t.zb[b]);
    m.flags[0] = flags;
    m.anchor[0] = std::min(t.anchor[a], t.anchor[b]);
    const std::size_t covered = mergedSub_.size() / stride;
    for (std::size_t c = 0; c < no; ++c) {
        double sum = 0.0;
        for (std::size_t q = 0; q < covered; ++q) sum += mergedSub_[q * stride + 2 + c];
        const float v = values.stored(int(c), sum / double(covered));
        if (int(c) < layout_.alphaCount)
            m.alphaAt(0)[c] = v;
        else
            m.valueAt(0)[int(c) - layout_.alphaCount] = v;
    }
}

double LimitMerger::evaluate(const OrderedHits& hits, ClusterValues& values,
                             const ClusterList& clusters, std::uint32_t a, std::uint32_t b,
                             Flags flags, double& tie) {
    buildMerged(hits, values, clusters, a, b, flags);
    kernel_.set(plan_, slot_, mergedSample_.zf[0], mergedSample_.zb[0], flags,
                mergedSample_.alphaAt(0), mergedSample_.valueAt(0), true);
    const SampleTable& s = *samples_;
    const Mask covered = effectiveMask(s.mask[a]) | effectiveMask(s.mask[b]);
    delta_.assign(std::size_t(nout_), 0.0);
    tie = 0.0;
    std::size_t seen = 0;
    int measured[kSubpixelCount];
    std::fill(std::begin(measured), std::end(measured), 0);
    classDelta_.resize(kSubpixelCount * std::size_t(nout_));
    for (Mask bits = covered; bits; bits &= bits - 1) {
        const int sp = lowestBit(bits);
        const int rep = coverClass_[sp];
        double* d = &classDelta_[std::size_t(rep) * std::size_t(nout_)];
        if (measured[rep]) {
            // Same cover list as an earlier subpixel: the same change (a, b cover both or neither).
        } else if (!layered_[rep] || !layeredChange(sp, a, b, flags, d)) {
            meter_->add(cover_[sp].size());
            index_.clear();
            bool placed = false;
            for (std::uint32_t k : cover_[sp]) {
                if (k == a || k == b) continue;
                if (!placed && before(slot_, k)) {
                    index_.push_back(slot_);
                    placed = true;
                }
                index_.push_back(k);
            }
            if (!placed) index_.push_back(slot_);
            const std::size_t was = seen;
            const double* after = lookup(seen);
            if (seen != was)
                values.composite(kernel_, index_.data(), index_.size(), const_cast<double*>(after));
            const double* now = &result_[std::size_t(rep) * std::size_t(nout_)];
            for (int c = 0; c < nout_; ++c) d[c] = after[c] - now[c];
        }
        measured[rep] = 1;
        double largest = 0.0;
        for (int c = 0; c < nout_; ++c) {
            delta_[std::size_t(c)] += d[c];
            largest = std::max(largest, std::fabs(d[c]));
        }
        tie += largest;
    }
    double cost = 0.0;
    for (double d : delta_) cost = std::max(cost, std::fabs(d));
    tie /= kSubpixelCount;
    return cost / kSubpixelCount;
}

void LimitMerger::makeCandidates(bool mixed) {
    const SampleTable& s = *samples_;
    std::swap(previous_, candidates_);
    meter_->add(alive_.size() + previous_.size());
    candidates_.clear();
    order_.clear();
    for (std::uint32_t k = 0; k < alive_.size(); ++k)
        if (alive_[k]) order_.push_back(k);
    std::sort(order_.begin(), order_.end(),
              [&](std::uint32_t a, std::uint32_t b) { return before(a, b); });
    auto add = [&](std::uint32_t a, std::uint32_t b) {
        candidates_.push_back({std::min(a, b), std::max(a, b), 0.0, 0.0, 0, false});
    };
    if (!mixed) {
        classes_.clear();
        for (std::uint32_t k : order_) {
            auto it = std::find_if(classes_.begin(), classes_.end(),
                                   [&](const auto& c) { return c.first == s.flags[k]; });
            if (it == classes_.end())
                classes_.push_back({s.flags[k], 1});
            else
                ++it->second;
        }
        for (std::size_t ii = 0; ii < order_.size(); ++ii) {
            const std::uint32_t i = order_[ii];
            const auto cls = std::find_if(classes_.begin(), classes_.end(),
                                          [&](const auto& c) { return c.first == s.flags[i]; });
            meter_->add(classes_.size() + 1);
            const bool all = cls->second <= kAllPairsUpTo;
            std::size_t taken = 0;
            for (std::size_t jj = ii + 1; jj < order_.size() && (all || taken < kWindow); ++jj) {
                const std::uint32_t j = order_[jj];
                meter_->add(1);
                if (s.flags[j] != s.flags[i]) continue;
                add(i, j);
                ++taken;
            }
        }
    } else {
        // Only when each flags value has one sample left: volumetric with hard surface.
        meter_->add(order_.size() * order_.size());
        for (std::size_t ii = 0; ii < order_.size(); ++ii)
            for (std::size_t jj = ii + 1; jj < order_.size(); ++jj)
                if ((s.flags[order_[ii]] ^ s.flags[order_[jj]]) == kFlagHardSurface)
                    add(order_[ii], order_[jj]);
    }
    std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& x, const Candidate& y) {
        return x.a < y.a || (x.a == y.a && x.b < y.b);
    });
    // Keep the measures of pairs that were candidates before (they are re-checked for staleness).
    std::size_t p = 0;
    for (Candidate& c : candidates_) {
        while (p < previous_.size() &&
               (previous_[p].a < c.a || (previous_[p].a == c.a && previous_[p].b < c.b)))
            ++p;
        if (p < previous_.size() && previous_[p].a == c.a && previous_[p].b == c.b)
            c = previous_[p];
    }
}

bool LimitMerger::stale(const Candidate& c) const {
    if (c.epoch == 0) return true;
    const SampleTable& s = *samples_;
    meter_->add(1);
    for (Mask b = effectiveMask(s.mask[c.a]) | effectiveMask(s.mask[c.b]); b; b &= b - 1)
        if (changed_[std::size_t(lowestBit(b))] > c.epoch) return true;
    return false;
}

void LimitMerger::measure(const OrderedHits& hits, ClusterValues& values,
                          const ClusterList& clusters, Candidate& c, std::uint32_t epoch) {
    const SampleTable& s = *samples_;
    const Flags fa = s.flags[c.a], fb = s.flags[c.b];
    if (fa == fb) {
        c.cost = evaluate(hits, values, clusters, c.a, c.b, fa, c.tie);
        c.hard = isHardSurface(fa);
    } else { // take the interpolation that changes the pixel less
        double tieHard, tieLog;
        const double hard =
            evaluate(hits, values, clusters, c.a, c.b, fa | kFlagHardSurface, tieHard);
        const double log =
            evaluate(hits, values, clusters, c.a, c.b, fa & ~kFlagHardSurface, tieLog);
        c.hard = hard < log || (hard == log && tieHard <= tieLog);
        c.cost = c.hard ? hard : log;
        c.tie = c.hard ? tieHard : tieLog;
    }
    c.epoch = epoch;
}

// Merges c.b into c.a and updates the subpixel state; returns the cost.
double LimitMerger::accept(const OrderedHits& hits, ClusterValues& values, ClusterList& clusters,
                           const Candidate& c, std::uint32_t& epoch) {
    SampleTable& samples = *samples_;
    const std::uint32_t a = c.a, b = c.b;
    const Flags fa = samples.flags[a];
    const Flags flags = fa == samples.flags[b] ? fa
                        : c.hard               ? fa | kFlagHardSurface
                                               : fa & ~kFlagHardSurface;
    buildMerged(hits, values, clusters, a, b, flags);
    // Members: the two lists merged by position (two parts of one hit become one member).
    merged_.clear();
    const Member *ma = clusters.members(a), *mb = clusters.members(b);
    const std::uint32_t na = clusters.clusters[a].count, nb = clusters.clusters[b].count;
    for (std::uint32_t i = 0, j = 0; i < na || j < nb;) {
        if (j == nb || (i < na && ma[i].position < mb[j].position))
            merged_.push_back(ma[i++]);
        else if (i == na || mb[j].position < ma[i].position)
            merged_.push_back(mb[j++]);
        else
            merged_.push_back({ma[i].position, ma[i++].mask | mb[j++].mask});
    }
    subBegin_[a] = subPool_.size();
    subPool_.insert(subPool_.end(), mergedSub_.begin(), mergedSub_.end());
    clusters.clusters[a] = {std::uint32_t(clusters.pool.size()), std::uint32_t(merged_.size()),
                            flags};
    clusters.pool.insert(clusters.pool.end(), merged_.begin(), merged_.end());
    const Mask old = effectiveMask(samples.mask[a]) | effectiveMask(samples.mask[b]);
    for (Mask m = old; m; m &= m - 1) {
        auto& list = cover_[lowestBit(m)];
        meter_->add(list.size());
        list.erase(std::remove_if(list.begin(), list.end(),
                                  [&](std::uint32_t k) { return k == a || k == b; }),
                   list.end());
    }
    samples.copy(a, mergedSample_, 0);
    alive_[b] = 0;
    kernel_.set(plan_, a, samples.zf[a], samples.zb[a], samples.flags[a], samples.alphaAt(a),
                samples.valueAt(a), true);
    const Mask now = effectiveMask(samples.mask[a]);
    ++epoch;
    auto less = [&](std::uint32_t x, std::uint32_t y) { return before(x, y); };
    for (Mask m = now; m; m &= m - 1) {
        const int s = lowestBit(m);
        auto& list = cover_[s];
        list.insert(std::lower_bound(list.begin(), list.end(), a, less), a);
        changed_[std::size_t(s)] = epoch;
        stale_[s] = true;
    }
    classifySubpixels(values);
    return c.cost;
}

// Lazy phase: candidates of sample k with its same-flags neighbours in depth order.
void LimitMerger::pushNeighbours(const OrderedHits& hits, ClusterValues& values,
                                 const ClusterList& clusters, std::size_t position,
                                 std::uint32_t epoch) {
    const SampleTable& s = *samples_;
    const std::uint32_t k = depthOrder_[position];
    const std::ptrdiff_t at = std::ptrdiff_t(position);
    auto heapLess = [](const Candidate& x, const Candidate& y) {
        return worse(x.cost, x.tie, x.a, x.b, y.cost, y.tie, y.a, y.b);
    };
    for (int dir : {-1, 1}) {
        std::size_t taken = 0;
        for (std::ptrdiff_t i = at + dir;
             i >= 0 && i < std::ptrdiff_t(depthOrder_.size()) && taken < kLazyWindow; i += dir) {
            const std::uint32_t j = depthOrder_[std::size_t(i)];
            meter_->add(1);
            if (s.flags[j] != s.flags[k]) continue;
            ++taken;
            // A pair is pushed by the later of its two samples in depth order (no duplicates),
            // except around a freshly merged sample, which pushes both ways.
            if (dir < 0 || epoch > 1) {
                Candidate c{std::min(j, k), std::max(j, k), 0.0, 0.0, 0, false};
                measure(hits, values, clusters, c, epoch);
                heap_.push_back(c);
                std::push_heap(heap_.begin(), heap_.end(), heapLess);
            }
        }
    }
}

double LimitMerger::merge(const OrderedHits& hits, ClusterValues& values, ClusterList& clusters,
                          SampleTable& samples, long limit, std::uint64_t& merges,
                          WorkMeter& meter) {
    samples_ = &samples;
    meter_ = &meter;
    const std::size_t n = samples.size();
    slot_ = std::uint32_t(n);
    alive_.assign(n, 1);
    std::size_t aliveCount = n;
    kernel_.reset(plan_, n + 1);
    for (std::size_t k = 0; k < n; ++k)
        kernel_.set(plan_, k, samples.zf[k], samples.zb[k], samples.flags[k], samples.alphaAt(k),
                    samples.valueAt(k), true);
    depthOrder_.resize(n);
    std::iota(depthOrder_.begin(), depthOrder_.end(), 0u);
    std::sort(depthOrder_.begin(), depthOrder_.end(),
              [&](std::uint32_t a, std::uint32_t b) { return before(a, b); });
    for (auto& c : cover_) c.clear();
    for (std::uint32_t k : depthOrder_)
        for (Mask b = effectiveMask(samples.mask[k]); b; b &= b - 1)
            cover_[lowestBit(b)].push_back(k);
    subPool_.clear();
    subBegin_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        subBegin_[k] = subPool_.size();
        values.subpixels(hits, clusters.members(k), clusters.clusters[k].count, subPool_);
    }
    result_.assign(kSubpixelCount * std::size_t(nout_), 0.0);
    rankStride_ = n;
    rank_.resize(kSubpixelCount * n);
    std::fill(std::begin(stale_), std::end(stale_), true);
    classifySubpixels(values);
    changed_.assign(kSubpixelCount, 0);
    std::uint32_t epoch = 1;
    candidates_.clear();
    previous_.clear();
    heap_.clear();
    double total = 0.0;
    auto heapLess = [](const Candidate& x, const Candidate& y) {
        return worse(x.cost, x.tie, x.a, x.b, y.cost, y.tie, y.a, y.b);
    };

    // Lazy phase.
    if (aliveCount > kExactBelow && long(aliveCount) > limit) {
        for (std::size_t i = 0; i < depthOrder_.size(); ++i)
            pushNeighbours(hits, values, clusters, i, epoch);
        while (aliveCount > kExactBelow && long(aliveCount) > limit && !heap_.empty()) {
            meter_->add(1);
            std::pop_heap(heap_.begin(), heap_.end(), heapLess);
            Candidate c = heap_.back();
            heap_.pop_back();
            if (!alive_[c.a] || !alive_[c.b]) continue;
            if (stale(c)) {
                measure(hits, values, clusters, c, epoch);
                heap_.push_back(c);
                std::push_heap(heap_.begin(), heap_.end(), heapLess);
                continue;
            }
            total += accept(hits, values, clusters, c, epoch);
            ++merges;
            --aliveCount;
            meter_->add(depthOrder_.size());
            depthOrder_.erase(std::find(depthOrder_.begin(), depthOrder_.end(), c.b));
            depthOrder_.erase(std::find(depthOrder_.begin(), depthOrder_.end(), c.a));
            const auto at =
                std::lower_bound(depthOrder_.begin(), depthOrder_.end(), c.a,
                                 [&](std::uint32_t x, std::uint32_t y) { return before(x, y); });
            const std::size_t position =
                std::size_t(depthOrder_.insert(at, c.a) - depthOrder_.begin());
            pushNeighbours(hits, values, clusters, position, epoch);
        }
    }

    // Exact phase.
    bool mixed = false;
    while (long(aliveCount) > limit) {
        makeCandidates(mixed);
        if (candidates_.empty()) {
            if (mixed) break;
            mixed = true;
            continue;
        }
        std::size_t best = 0;
        for (std::size_t ci = 0; ci < candidates_.size(); ++ci) {
            Candidate& c = candidates_[ci];
            if (stale(c)) measure(hits, values, clusters, c, epoch);
            const Candidate& b = candidates_[best];
            if (worse(b.cost, b.tie, b.a, b.b, c.cost, c.tie, c.a, c.b)) best = ci;
        }
        total += accept(hits, values, clusters, candidates_[best], epoch);
        ++merges;
        --aliveCount;
        mixed = false;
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
