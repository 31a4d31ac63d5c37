// What a cluster stores: per subpixel, the exact composite of its hits there; over the cluster,
// the mean of those composites. Also the colour/alpha refinement that splits a cluster whose
// subpixel composites spread beyond the tolerances.
#include "cluster.h"
#include "op_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace deep::detail {

void PixelHits::clear() {
    mask.clear();
    zf.clear();
    zb.clear();
    flags.clear();
    id.clear();
    normal.clear();
    alpha.clear();
    value.clear();
}

void PixelSamples::clear() {
    mask.clear();
    zf.clear();
    zb.clear();
    flags.clear();
    alpha.clear();
    value.clear();
    source.clear();
}

GroupPlan::GroupPlan(const HitLayout& layout) {
    for (int a = 0; a < layout.alphaCount; ++a) {
        alpha.push_back(a);
        values.emplace_back();
    }
    bool emission = false;
    for (int v = 0; v < layout.valueCount(); ++v) {
        const int a = layout.valueAlpha[std::size_t(v)];
        if (a >= 0)
            values[std::size_t(a)].push_back(v);
        else
            emission = true;
    }
    if (emission) {
        alpha.push_back(-1);
        values.emplace_back();
        for (int v = 0; v < layout.valueCount(); ++v)
            if (layout.valueAlpha[std::size_t(v)] < 0) values.back().push_back(v);
    }
}

void KernelInput::reset(const GroupPlan& plan, std::size_t n) {
    zf.resize(n);
    kind.resize(n);
    groups.resize(plan.alpha.size());
    for (std::size_t g = 0; g < groups.size(); ++g) {
        groups[g].colorCount = int(plan.values[g].size());
        groups[g].zb.resize(n);
        groups[g].alpha.resize(n);
        groups[g].color.resize(n * std::size_t(groups[g].colorCount));
    }
}

void KernelInput::set(const GroupPlan& plan, std::size_t i, float zFront, float zBack, Flags flags,
                      const float* alpha, const float* value, bool holdout) {
    zf[i] = zFront;
    kind[i] = std::uint8_t((isHardSurface(flags) ? kKindHard : 0) |
                           (holdout && isMatte(flags) ? kKindMatte : 0));
    for (std::size_t g = 0; g < groups.size(); ++g) {
        Group& grp = groups[g];
        const double a = plan.alpha[g] >= 0 ? double(alpha[plan.alpha[g]]) : 0.0;
        grp.alpha[i] = a;
        // A log sample of alpha 1 is opaque just behind its front: a point there, exactly.
        grp.zb[i] = !isHardSurface(flags) && a >= 1.0 ? double(zFront) : double(zBack);
        for (int c = 0; c < grp.colorCount; ++c)
            grp.color[i * std::size_t(grp.colorCount) + std::size_t(c)] =
                value[plan.values[g][std::size_t(c)]];
    }
}

SampleSet KernelInput::sampleSet(std::size_t g) const {
    const Group& grp = groups[g];
    return SampleSet{zf.data(),        grp.zb.data(), grp.alpha.data(),
                     grp.color.data(), kind.data(),   grp.colorCount};
}

ClusterValues::ClusterValues(const HitLayout& layout, const GroupPlan& plan)
    : layout_(layout), plan_(plan), nout_(layout.outputCount()) {
    std::size_t most = 0;
    for (const auto& v : plan.values) most = std::max(most, v.size());
    color_.resize(most);
}

void ClusterValues::composite(const KernelInput& in, const std::uint32_t* index, std::size_t n,
                              double* out) {
    for (std::size_t g = 0; g < plan_.alpha.size(); ++g) {
        const CompositeResult r =
            detail::composite(in.sampleSet(g), index, n, 0, color_.data(), scratch_);
        if (plan_.alpha[g] >= 0) out[plan_.alpha[g]] = r.alpha;
        const auto& values = plan_.values[g];
        for (std::size_t c = 0; c < values.size(); ++c)
            out[layout_.alphaCount + values[c]] = color_[c];
    }
}

namespace {

constexpr std::uint64_t kHashBasis = 0xCBF29CE484222325ULL;

std::uint64_t hashStep(std::uint64_t h, std::uint64_t v) {
    return (h ^ v) * 0x100000001B3ULL;
}

// Member indices 0..63 ordered by hashStep(kHashBasis, k): a disjoint cluster's group order.
constexpr std::size_t kOrderedMembers = 64;
std::array<std::uint8_t, kOrderedMembers> hashOrder() {
    std::array<std::uint8_t, kOrderedMembers> order{};
    for (std::size_t k = 0; k < kOrderedMembers; ++k) order[k] = std::uint8_t(k);
    std::sort(order.begin(), order.end(), [](std::uint8_t a, std::uint8_t b) {
        return hashStep(kHashBasis, a) < hashStep(kHashBasis, b);
    });
    return order;
}

} // namespace

void ClusterValues::groupValues(const OrderedHits& hits) {
    groupValue_.resize(groupMask_.size() * std::size_t(nout_));
    for (std::size_t g = 0; g < groupMask_.size(); ++g) {
        const std::uint32_t* index = groupList(g);
        const std::size_t count = groupListSize(g);
        double* out = &groupValue_[g * std::size_t(nout_)];
        if (count == 1) { // one hit: its own values (what the kernel returns for it)
            const std::size_t p = index[0];
            for (int a = 0; a < layout_.alphaCount; ++a)
                out[a] = hits.alpha[p * std::size_t(layout_.alphaCount) + std::size_t(a)];
            for (int v = 0; v < layout_.valueCount(); ++v)
                out[layout_.alphaCount + v] =
                    hits.value[p * std::size_t(layout_.valueCount()) + std::size_t(v)];
        } else {
            composite(hits.kernel, index, count, out);
        }
    }
}

bool ClusterValues::disjointGroups(const Member* members, std::size_t n) {
    // Members covering disjoint subpixels: each member's subpixels are one group whose list is
    // that member alone, and every subpixel's hash is hashStep(basis, k) of its one member k.
    // The hash step is a bijection of k, so the groups are the members ordered by that hash.
    Mask seen = 0;
    for (std::size_t k = 0; k < n; ++k) {
        if (seen & members[k].mask) return false;
        seen |= members[k].mask;
    }
    groupMask_.clear();
    groupHit_.clear();
    auto take = [&](std::size_t k) {
        if (!members[k].mask) return;
        groupMask_.push_back(members[k].mask);
        groupHit_.push_back(members[k].position);
    };
    if (n <= kOrderedMembers) {
        static const std::array<std::uint8_t, kOrderedMembers> order = hashOrder();
        for (std::uint8_t k : order)
            if (k < n) take(k);
        return true;
    }
    byHash_.clear();
    for (std::size_t k = 0; k < n; ++k)
        byHash_.push_back({hashStep(kHashBasis, k), std::uint32_t(k)});
    std::sort(byHash_.begin(), byHash_.end());
    for (const auto& e : byHash_) take(e.second);
    return true;
}

void ClusterValues::groups(const OrderedHits& hits, const Member* members, std::size_t n) {
    disjoint_ = disjointGroups(members, n);
    if (disjoint_) {
        groupValues(hits);
        return;
    }
    // Per subpixel: the members covering it (positions, ascending) and a hash of that list.
    Mask all = 0;
    for (std::size_t k = 0; k < n; ++k) all |= members[k].mask;
    for (Mask b = all; b; b &= b - 1) {
        const int s = __builtin_ctzll(b);
        bitList_[s].clear();
        bitHash_[s] = kHashBasis;
    }
    for (std::size_t k = 0; k < n; ++k)
        for (Mask b = members[k].mask; b; b &= b - 1) {
            const int s = __builtin_ctzll(b);
            bitList_[s].push_back(members[k].position);
            bitHash_[s] = hashStep(bitHash_[s], k);
        }
    // Subpixels with equal lists form a group (bits ordered by hash, lists compared on equal hash).
    bits_.clear();
    for (Mask b = all; b; b &= b - 1) bits_.push_back(__builtin_ctzll(b));
    std::sort(bits_.begin(), bits_.end(), [&](int x, int y) {
        return bitHash_[x] < bitHash_[y] || (bitHash_[x] == bitHash_[y] && x < y);
    });
    groupMask_.clear();
    groupFirst_.clear();
    std::size_t run = 0; // first group of the current run of equal hashes
    for (std::size_t i = 0; i < bits_.size(); ++i) {
        const int s = bits_[i];
        if (i == 0 || bitHash_[s] != bitHash_[bits_[i - 1]]) run = groupMask_.size();
        std::size_t g = run;
        while (g < groupMask_.size() && bitList_[groupFirst_[g]] != bitList_[s]) ++g;
        if (g == groupMask_.size()) {
            groupMask_.push_back(0);
            groupFirst_.push_back(s);
        }
        groupMask_[g] |= Mask(1) << s;
    }
    groupValues(hits);
}

void SampleTable::resize(std::size_t n) {
    mask.resize(n);
    zf.resize(n);
    zb.resize(n);
    flags.resize(n);
    anchor.resize(n);
    alpha.resize(n * std::size_t(alphaCount));
    value.resize(n * std::size_t(valueCount));
}

void SampleTable::copy(std::size_t to, const SampleTable& src, std::size_t from) {
    mask[to] = src.mask[from];
    zf[to] = src.zf[from];
    zb[to] = src.zb[from];
    flags[to] = src.flags[from];
    anchor[to] = src.anchor[from];
    std::copy_n(src.alphaAt(from), alphaCount, alphaAt(to));
    std::copy_n(src.valueAt(from), valueCount, valueAt(to));
}

void ClusterValues::sample(const OrderedHits& hits, const Member* members, std::size_t n,
                           Flags flags, SampleTable& out, std::size_t i, const float* mean) {
    Mask mask = 0;
    bool legacy = true;
    std::uint32_t anchor = members[0].position;
    float zf = hits.zf[anchor], zb = hits.zb[anchor];
    for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t p = members[k].position;
        mask |= members[k].mask;
        legacy = legacy && hits.legacy[p];
        zf = std::min(zf, hits.zf[p]);
        zb = std::max(zb, hits.zb[p]);
        anchor = std::min(anchor, p);
    }
    out.mask[i] = legacy && mask == kMaskFull ? kMaskEmpty : mask;
    out.zf[i] = zf;
    out.zb[i] = zb;
    out.flags[i] = flags;
    out.anchor[i] = anchor;
    if (n == 1) { // a single hit (or part of one) is stored bit for bit
        const std::size_t p = members[0].position;
        std::copy_n(hits.alpha.data() + p * std::size_t(layout_.alphaCount), layout_.alphaCount,
                    out.alphaAt(i));
        std::copy_n(hits.value.data() + p * std::size_t(layout_.valueCount()), layout_.valueCount(),
                    out.valueAt(i));
        return;
    }
    if (mean) {
        std::copy_n(mean, layout_.alphaCount, out.alphaAt(i));
        std::copy_n(mean + layout_.alphaCount, layout_.valueCount(), out.valueAt(i));
        return;
    }
    groups(hits, members, n);
    storedMean(out.alphaAt(i), out.valueAt(i));
}

void ClusterValues::subpixels(const OrderedHits& hits, const Member* members, std::size_t n,
                              std::vector<double>& out) {
    groups(hits, members, n);
    int groupOfBit[kSubpixelCount];
    Mask all = 0;
    for (std::size_t g = 0; g < groupMask_.size(); ++g) {
        all |= groupMask_[g];
        for (Mask b = groupMask_[g]; b; b &= b - 1) groupOfBit[__builtin_ctzll(b)] = int(g);
    }
    for (Mask b = all; b; b &= b - 1) {
        const int s = __builtin_ctzll(b);
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        const std::size_t g = std::size_t(groupOfBit[s]);
        const std::uint32_t* index = groupList(g);
        for (std::size_t k = 0; k < groupListSize(g); ++k) {
            lo = std::min(lo, double(hits.zf[index[k]]));
            hi = std::max(hi, double(hits.zb[index[k]]));
        }
        out.push_back(lo);
        out.push_back(hi);
        const double* v = &groupValue_[g * std::size_t(nout_)];
        out.insert(out.end(), v, v + nout_);
    }
}

float ClusterValues::stored(int c, double v) const {
    return c < layout_.alphaCount
               ? storedValue(layout_.alphaType[std::size_t(c)], float(v))
               : storedValue(layout_.valueType[std::size_t(c - layout_.alphaCount)], float(v));
}

// The mean over the covered subpixels of the group composites, rounded as the channel stores it.
// Equal composites give back that value exactly (bit counts times a float are exact in double).
void ClusterValues::storedMean(float* alpha, float* value) {
    weight_.resize(groupMask_.size());
    double total = 0.0;
    for (std::size_t g = 0; g < groupMask_.size(); ++g)
        total += weight_[g] = bitCount(groupMask_[g]);
    for (int c = 0; c < nout_; ++c) {
        double sum = 0.0;
        for (std::size_t g = 0; g < groupMask_.size(); ++g)
            sum += weight_[g] * groupValue_[g * std::size_t(nout_) + std::size_t(c)];
        const float v = stored(c, sum / total);
        if (c < layout_.alphaCount)
            alpha[c] = v;
        else
            value[c - layout_.alphaCount] = v;
    }
}

void refineByValue(const OrderedHits& hits, const CollapseOptions& options, const HitLayout& layout,
                   ClusterValues& values, const ClusterList& in, ClusterList& out,
                   RefineScratch& s) {
    out.clear();
    s.hasMean.clear();
    const int nout = layout.outputCount();
    s.tol.assign(std::size_t(nout), -1.0); // per output channel; negative = not checked
    for (int c = 0; c < nout; ++c) {
        const auto& tol = c < layout.alphaCount ? options.alphaTolerance : options.colorTolerance;
        if (tol) s.tol[std::size_t(c)] = std::max(0.0, double(*tol));
    }
    auto copyCluster = [&](std::size_t c, Mask part) {
        ClusterList::Entry e;
        e.begin = std::uint32_t(out.pool.size());
        e.flags = in.clusters[c].flags;
        const Member* m = in.members(c);
        for (std::uint32_t k = 0; k < in.clusters[c].count; ++k)
            if (m[k].mask & part) out.pool.push_back({m[k].position, m[k].mask & part});
        e.count = std::uint32_t(out.pool.size() - e.begin);
        out.clusters.push_back(e);
        s.hasMean.push_back(0);
    };
    for (std::size_t c = 0; c < in.clusters.size(); ++c) {
        if (in.clusters[c].count < 2) {
            copyCluster(c, kMaskFull);
            continue;
        }
        // Complete linkage over the subpixel groups, in group order: a group joins the first
        // sub-cluster whose spread stays within every tolerance with it.
        values.groups(hits, in.members(c), in.clusters[c].count);
        s.mask.clear();
        s.lo.clear();
        s.hi.clear();
        for (std::size_t g = 0; g < values.groupCount(); ++g) {
            const double* v = values.groupValue(g);
            std::size_t sub = 0;
            for (; sub < s.mask.size(); ++sub) {
                const double* lo = &s.lo[sub * std::size_t(nout)];
                const double* hi = &s.hi[sub * std::size_t(nout)];
                bool fits = true;
                for (int k = 0; k < nout && fits; ++k) {
                    const double tol = s.tol[std::size_t(k)];
                    fits = tol < 0.0 || std::max(hi[k], v[k]) - std::min(lo[k], v[k]) <= tol;
                }
                if (fits) break;
            }
            if (sub == s.mask.size()) {
                s.mask.push_back(0);
                s.lo.insert(s.lo.end(), v, v + nout);
                s.hi.insert(s.hi.end(), v, v + nout);
            }
            s.mask[sub] |= values.groupMask(g);
            for (int k = 0; k < nout; ++k) {
                double& lo = s.lo[sub * std::size_t(nout) + std::size_t(k)];
                double& hi = s.hi[sub * std::size_t(nout) + std::size_t(k)];
                lo = std::min(lo, v[k]);
                hi = std::max(hi, v[k]);
            }
        }
        if (s.mask.size() > in.clusters[c].count) { // more samples than hits: keep the hits
            for (std::uint32_t k = 0; k < in.clusters[c].count; ++k) {
                out.clusters.push_back({std::uint32_t(out.pool.size()), 1, in.clusters[c].flags});
                out.pool.push_back(in.members(c)[k]);
                s.hasMean.push_back(0);
            }
            continue;
        }
        for (Mask m : s.mask) copyCluster(c, m);
        // Kept whole with every member: the groups just built are the stored sample's own.
        if (s.mask.size() == 1 && out.clusters.back().count == in.clusters[c].count) {
            s.hasMean.back() = 1;
            s.mean.resize(out.clusters.size() * std::size_t(nout));
            float* mean = &s.mean[(out.clusters.size() - 1) * std::size_t(nout)];
            values.storedMean(mean, mean + layout.alphaCount);
        }
    }
}

} // namespace deep::detail
