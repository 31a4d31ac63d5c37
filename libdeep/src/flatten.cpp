// flatten(): per pixel, sanitise and sort the samples, partition the 64 subpixels into groups
// that see the same samples, composite each group once (composite_kernel), then filter.
#include "composite_groups.h"
#include "composite_kernel.h"
#include "deep/radix_sort.h"
#include "flatten_rows.h"
#include "op_support.h"
#include "subpixel_groups.h"

#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/pixel_filter.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

namespace deep {
namespace {

using detail::KernelScratch;
using detail::SampleSet;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Which input feeds each output channel, and how the outputs group by alpha.
struct AlphaGroup {
    int alphaChannel = -1;    // input channel index, -1 = no alpha (pure emission)
    std::vector<int> inputs;  // colour inputs composited under this alpha
    std::vector<int> outputs; // their output channel indices
    int alphaOutput = -1;     // output index of the alpha itself, or -1
};

struct Plan {
    std::vector<std::string> names;
    std::vector<AlphaGroup> groups;
    int zOutput = -1;
    int zGroup = 0; // the group whose nearest depth becomes Z
};

Plan makePlan(const DeepImage& image, const FlattenOptions& o) {
    std::vector<int> inputs;
    if (o.channels.empty()) {
        for (int c = 0; c < image.channelCount(); ++c)
            if (image.channels()[std::size_t(c)].role != ChannelRole::Id) inputs.push_back(c);
    } else {
        for (const auto& name : o.channels) {
            const int c = image.findChannel(name);
            if (c < 0) throw Error("flatten: the image has no channel '" + name + "'");
            inputs.push_back(c);
        }
    }
    Plan plan;
    const int mainAlpha = image.findChannel("A");
    auto groupFor = [&](int alpha) -> AlphaGroup& {
        for (auto& g : plan.groups)
            if (g.alphaChannel == alpha) return g;
        plan.groups.push_back(AlphaGroup{});
        plan.groups.back().alphaChannel = alpha;
        return plan.groups.back();
    };
    for (int c : inputs) {
        const Channel& ch = image.channels()[std::size_t(c)];
        const int out = int(plan.names.size());
        plan.names.push_back(ch.name);
        if (ch.role == ChannelRole::Alpha) {
            groupFor(c).alphaOutput = out;
        } else {
            // Colour under its own alpha; ids asked for explicitly composite like colour under A.
            AlphaGroup& g = groupFor(ch.role == ChannelRole::Color ? ch.alpha : mainAlpha);
            g.inputs.push_back(c);
            g.outputs.push_back(out);
        }
    }
    if (plan.groups.empty()) plan.groups.push_back(AlphaGroup{mainAlpha, {}, {}, -1});
    for (std::size_t g = 0; g < plan.groups.size(); ++g)
        if (plan.groups[g].alphaChannel == mainAlpha) plan.zGroup = int(g);
    if (o.depth) {
        if (std::find(plan.names.begin(), plan.names.end(), "Z") != plan.names.end())
            throw Error("flatten: 'Z' is both a requested channel and the depth output");
        plan.zOutput = int(plan.names.size());
        plan.names.push_back("Z");
    }
    return plan;
}

struct Counters {
    std::size_t samples = 0, nonFinite = 0, alphaClamped = 0, badDepths = 0;
};

// One pixel's samples prepared for the kernel: sanitised, in (zf, zb) order, per alpha group.
struct PixelScratch {
    std::vector<std::uint32_t> order, index;
    std::vector<double> zf0, zb0;             // sanitised depths in sorted order
    std::vector<std::uint8_t> kind0;          // kinds in sorted order
    std::vector<double> zf, zb, alpha, color; // per alpha group, plus merged additive entries
    std::vector<std::uint8_t> kind;
    std::vector<Mask> mask;
    std::vector<double> weight; // additive partial-coverage weight, 1 otherwise
    std::vector<std::uint8_t> additive;
    std::vector<Mask> groups;
    // Each group's samples (indices in depth order), all groups' lists one after another.
    std::vector<std::uint32_t> groupStart, groupList;
    std::vector<Mask> touched; // per sample: the groups it covers, one bit a group
    std::vector<std::pair<std::uint64_t, std::uint32_t>> byDepth, byDepthScratch;
    std::vector<double> value; // per output channel
    std::vector<double> groupColor, groupColors;
    KernelScratch kernel;
    detail::GroupScratch shared;
    std::vector<detail::CompositeResult> groupResults;
    detail::DirectPrefix prefix;
    std::vector<std::uint32_t> prefixIndex;
    Counters counters;
};

// True when composite() takes compositeDirectAnalytic() for these samples (analytic mode): a
// group small enough for the direct path whose samples are not disjoint.
bool directPath(const SampleSet& set, const std::vector<std::uint32_t>& index) {
    if (index.empty() || index.size() > detail::kSweepMinSamples) return false;
    for (std::size_t k = 1; k < index.size(); ++k) {
        const std::uint32_t i = index[k], p = index[k - 1];
        if (set.zf[i] < set.zb[p] || (set.zf[i] == set.zf[p] && set.zb[i] == set.zb[p]))
            return true;
    }
    return false;
}

// A flattened value as a float: a sum beyond the float range (only from inputs near FLT_MAX)
// saturates instead of becoming infinite, so that filtering can never make inf - inf = NaN.
float saturate(double v) {
    constexpr double kMax = std::numeric_limits<float>::max();
    return float(v > kMax ? kMax : v < -kMax ? -kMax : v);
}

double finiteOr0(float v, Counters& c) {
    if (std::isfinite(v)) return double(v);
    ++c.nonFinite;
    return 0.0;
}

class Flattener {
public:
    Flattener(const DeepImage& image, const FlattenOptions& o)
        : image_(image), o_(o), plan_(makePlan(image, o)), nout_(int(plan_.names.size())) {
        for (const AlphaGroup& ag : plan_.groups) {
            GroupData gd;
            if (ag.alphaChannel >= 0) gd.alpha = image_.channelData(ag.alphaChannel);
            for (int in : ag.inputs) {
                const bool isUint = image_.channels()[std::size_t(in)].type == ChannelType::Uint;
                gd.floats.push_back(isUint ? nullptr : image_.channelData(in));
                gd.uints.push_back(isUint ? image_.uintData(in) : nullptr);
            }
            groupData_.push_back(std::move(gd));
        }
    }

    const Plan& plan() const { return plan_; }

    // Flattens pixel p; appends (mask, values) groups to the out arrays.
    void pixel(std::size_t p, PixelScratch& s, std::vector<Mask>& outMasks,
               std::vector<float>& outValues) {
        const SampleRange r = image_.samples(p);
        s.counters.samples += r.count;
        if (r.count == 0) {
            emptyPixel(outMasks, outValues);
            return;
        }
        if (overWholePixel(r, s, outMasks, outValues)) return;
        s.kernel.steps = 0;
        s.kernel.stepLimit = o_.limits.maxStepsPerPixel;
        // Depths: drop NaN or -inf fronts (after swapping), swap reversed, make an endless
        // volume a point at its front. One pass finds the samples kept and whether they are
        // already in (front, back) order (std::is_sorted's answer).
        const float* zf = image_.zFront();
        const float* zb = image_.zBack();
        s.order.resize(r.count);
        std::size_t n = 0;
        bool sorted = true;
        float lastFront = 0.0f, lastBack = 0.0f;
        for (std::uint32_t i = 0; i < r.count; ++i) {
            const std::size_t k = r.begin + i;
            const float f = std::min(zf[k], zb[k]), b = std::max(zf[k], zb[k]);
            if (std::isnan(zf[k]) || std::isnan(zb[k]) ||
                f == -std::numeric_limits<float>::infinity()) {
                ++s.counters.badDepths;
                continue;
            }
            sorted = sorted && !(n > 0 && (f < lastFront || (f == lastFront && b < lastBack)));
            lastFront = f;
            lastBack = b;
            s.order[n++] = i;
        }
        s.order.resize(n);
        if (n == 0) {
            emptyPixel(outMasks, outValues);
            return;
        }
        auto front = [&](std::uint32_t i) { return std::min(zf[r.begin + i], zb[r.begin + i]); };
        auto back = [&](std::uint32_t i) { return std::max(zf[r.begin + i], zb[r.begin + i]); };
        if (!sorted) depthOrder(s, front, back);

        s.mask.resize(n);
        s.kind0.resize(n);
        s.weight.resize(n);
        s.additive.resize(n);
        s.zf0.resize(n);
        s.zb0.resize(n);
        bool uniform = true;
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t k = r.begin + s.order[j];
            if (zb[k] < zf[k]) ++s.counters.badDepths;
            s.zf0[j] = front(s.order[j]);
            s.zb0[j] = back(s.order[j]);
            if (std::isinf(s.zb0[j]) && !std::isinf(s.zf0[j])) {
                ++s.counters.badDepths; // an endless volume: treat as a point at its front
                s.zb0[j] = s.zf0[j];
            }
            const Flags f = o_.legacy ? 0 : image_.flags()[k];
            s.mask[j] = o_.legacy ? kMaskFull : effectiveMask(image_.masks()[k]);
            uniform = uniform && s.mask[j] == kMaskFull;
            s.kind0[j] = std::uint8_t((isHardSurface(f) ? detail::kKindHard : 0) |
                                      (isMatte(f) ? detail::kKindMatte : 0));
            s.additive[j] = isAdditive(f);
            const int count = partialCount(f);
            s.weight[j] = isAdditive(f) && count > 0 ? count / 256.0 : 1.0;
        }

        // Partition the subpixels: groups of bits that every sample either covers or misses.
        s.groups.assign(1, kMaskFull);
        if (!uniform) {
            // Once every subpixel is a group of its own nothing splits further.
            for (std::size_t j = 0; j < n && s.groups.size() < 64; ++j) {
                detail::splitSubpixelGroups(s.groups, s.mask[j]);
            }
        }

        // The first sample (in depth order) without the full mask; none when any is additive.
        std::size_t partialFirst = 0;
        while (partialFirst < n && s.mask[partialFirst] == kMaskFull) ++partialFirst;
        for (std::size_t j = 0; j < n; ++j)
            if (s.additive[j]) partialFirst = 0;
        s.prefixIndex.resize(partialFirst);

        bool anyAdditive = false;
        for (std::size_t j = 0; j < n; ++j) anyAdditive = anyAdditive || s.additive[j];

        const std::size_t firstGroup = outMasks.size();
        outMasks.insert(outMasks.end(), s.groups.begin(), s.groups.end());
        outValues.resize(outValues.size() + s.groups.size() * std::size_t(nout_), 0.0f);
        double zNearest = kInf;
        const int steps = o_.mode == FlattenMode::Numeric ? std::max(1, o_.steps) : 0;
        bool listed = false; // the groups' sample lists made (for the first group that overlaps)
        for (std::size_t gi = 0; gi < plan_.groups.size(); ++gi) {
            const AlphaGroup& ag = plan_.groups[gi];
            const int nc = int(ag.inputs.size());
            loadGroup(r, gi, s);
            s.groupColor.resize(std::size_t(nc));
            // Without overlaps anywhere in the pixel, every subpixel group composites with plain
            // "over" straight from the loaded arrays (no index list; additive merging is a no-op).
            const SampleSet set0{s.zf.data(),    s.zb.data(),   s.alpha.data(),
                                 s.color.data(), s.kind.data(), nc};
            const bool disjoint = detail::isDisjoint(set0, n);
            // Points with partial masks in front of or among volumes that cover the whole pixel:
            // every group in one pass (compositeGroups), when the per-group kernel could not
            // reach the work limit in this pixel (it counts at most one step per active sample,
            // interval, group and alpha group), so that a limit stops the pixels it stopped.
            const std::size_t ng = s.groups.size();
            if (!disjoint && steps == 0 && !anyAdditive && n <= detail::kGroupsMaxSamples &&
                (!s.kernel.stepLimit ||
                 plan_.groups.size() * ng * 2 * n * n <= s.kernel.stepLimit) &&
                detail::groupsShareVolumes(set0, s.mask.data(), n)) {
                s.groupResults.resize(ng);
                s.groupColors.resize(ng * std::size_t(nc));
                detail::compositeGroups(set0, s.mask.data(), n, s.groups.data(), ng,
                                        s.groupColors.data(), s.groupResults.data(), s.kernel,
                                        s.shared);
                for (std::size_t g = 0; g < ng; ++g)
                    store(firstGroup + g, ag, gi, s.groupColors.data() + g * std::size_t(nc),
                          s.groupResults[g], outValues, zNearest);
                continue;
            }
            // The samples in front of the first one with a partial mask are in every group and
            // come first in each group's index list: groups that take the direct analytic path
            // resume from that common part, computed once (the same arithmetic, the same bits).
            bool share = !disjoint && steps == 0 && s.groups.size() > 1 && partialFirst > 0;
            s.prefix.valid = false;
            bool prefixDone = false;
            for (std::size_t g = 0; g < s.groups.size(); ++g) {
                detail::CompositeResult res;
                if (disjoint) {
                    const SampleSet set{s.zf.data(),    s.zb.data(),   s.alpha.data(),
                                        s.color.data(), s.kind.data(), nc};
                    res = detail::compositeDisjoint(set, s.mask.data(), s.groups[g], n,
                                                    s.groupColor.data());
                } else {
                    if (!listed) groupLists(s, n);
                    listed = true;
                    s.index.assign(s.groupList.data() + s.groupStart[g],
                                   s.groupList.data() + s.groupStart[g + 1]);
                    mergeAdditive(s, nc);
                    const SampleSet set{s.zf.data(),    s.zb.data(),   s.alpha.data(),
                                        s.color.data(), s.kind.data(), nc};
                    try {
                        if (share && !prefixDone && directPath(set, s.index)) {
                            prefixDone = true;
                            std::iota(s.prefixIndex.begin(), s.prefixIndex.end(), 0u);
                            detail::directAnalyticPrefix(set, s.prefixIndex.data(), partialFirst,
                                                         s.zf[partialFirst], s.kernel, s.prefix);
                        }
                        if (!(s.prefix.valid && directPath(set, s.index) &&
                              detail::directAnalyticResume(set, s.index.data(), s.index.size(),
                                                           s.prefix, s.groupColor.data(), s.kernel,
                                                           res)))
                            res = detail::composite(set, s.index.data(), s.index.size(), steps,
                                                    s.groupColor.data(), s.kernel);
                    } catch (const detail::StepLimitExceeded& e) {
                        const std::size_t w = std::size_t(image_.width());
                        detail::throwOverWorkLimit("", image_.dataWindow().min.x + int(p % w),
                                                   image_.dataWindow().min.y + int(p / w), r.count,
                                                   detail::stepsOverLimit(e.limit));
                    }
                }
                store(firstGroup + g, ag, gi, s.groupColor.data(), res, outValues, zNearest);
            }
        }
        if (plan_.zOutput >= 0)
            for (std::size_t g = 0; g < s.groups.size(); ++g)
                outValues[(firstGroup + g) * std::size_t(nout_) + std::size_t(plan_.zOutput)] =
                    float(zNearest);
    }

    int outputCount() const { return nout_; }

private:
    // One subpixel group's composite of alpha group gi into its output values.
    void store(std::size_t outGroup, const AlphaGroup& ag, std::size_t gi, const double* color,
               const detail::CompositeResult& res, std::vector<float>& outValues,
               double& zNearest) const {
        float* v = outValues.data() + outGroup * std::size_t(nout_);
        for (std::size_t c = 0; c < ag.outputs.size(); ++c) v[ag.outputs[c]] = saturate(color[c]);
        if (ag.alphaOutput >= 0) v[ag.alphaOutput] = float(std::min(1.0, std::max(0.0, res.alpha)));
        if (int(gi) == plan_.zGroup) zNearest = std::min(zNearest, res.zNearest);
    }

    // s.order stably by (front, back): radix passes on the depths' bits (-0 as +0, so that ties
    // are the comparison's ties), the same permutation as std::stable_sort with that comparison.
    template <typename Front, typename Back>
    static void depthOrder(PixelScratch& s, Front front, Back back) {
        if (s.order.size() < 32) {
            std::stable_sort(s.order.begin(), s.order.end(), [&](std::uint32_t a, std::uint32_t b) {
                return front(a) < front(b) || (front(a) == front(b) && back(a) < back(b));
            });
            return;
        }
        const auto bits = [](float f) { return std::uint64_t(detail::numericOrderBits(f)); };
        s.byDepth.clear();
        for (const std::uint32_t i : s.order)
            s.byDepth.emplace_back(bits(front(i)) << 32 | bits(back(i)), i);
        detail::radixSort(s.byDepth, s.byDepthScratch, [](const auto& r) { return r.first; });
        for (std::size_t k = 0; k < s.order.size(); ++k) s.order[k] = s.byDepth[k].second;
    }

    // Every group's list of the samples (of the first n) that cover it, in depth order: one pass
    // over the samples, each visiting the fewer of its subpixels and the groups.
    static void groupLists(PixelScratch& s, std::size_t n) {
        const std::size_t ng = s.groups.size();
        std::uint8_t groupOf[kSubpixelCount];
        for (std::size_t g = 0; g < ng; ++g)
            for (Mask m = s.groups[g]; m; m &= m - 1) groupOf[__builtin_ctzll(m)] = std::uint8_t(g);
        s.touched.resize(n);
        s.groupStart.assign(ng + 1, 0);
        for (std::size_t j = 0; j < n; ++j) {
            const Mask m = s.mask[j];
            Mask t = 0;
            if (std::size_t(bitCount(m)) <= ng) {
                for (Mask b = m; b; b &= b - 1) t |= Mask(1) << groupOf[__builtin_ctzll(b)];
            } else {
                for (std::size_t g = 0; g < ng; ++g) t |= Mask((m & s.groups[g]) != 0) << g;
            }
            s.touched[j] = t;
            for (Mask b = t; b; b &= b - 1) ++s.groupStart[std::size_t(__builtin_ctzll(b)) + 1];
        }
        for (std::size_t g = 0; g < ng; ++g) s.groupStart[g + 1] += s.groupStart[g];
        s.groupList.resize(s.groupStart[ng]);
        // groupStart[g] as the fill position of g, then moved back.
        for (std::size_t j = 0; j < n; ++j)
            for (Mask b = s.touched[j]; b; b &= b - 1)
                s.groupList[s.groupStart[std::size_t(__builtin_ctzll(b))]++] = std::uint32_t(j);
        for (std::size_t g = ng; g > 0; --g) s.groupStart[g] = s.groupStart[g - 1];
        s.groupStart[0] = 0;
    }

    // Depth, kind, alpha and colour of every sample for one alpha group: sanitised, additive
    // weights applied, and log samples of alpha 1 turned into point samples at their front (they
    // are opaque just behind it, so this is exact and keeps the kernel's hazards finite).
    void loadGroup(const SampleRange& r, std::size_t gi, PixelScratch& s) {
        const AlphaGroup& ag = plan_.groups[gi];
        const GroupData& gd = groupData_[gi];
        const std::size_t n = s.order.size();
        const std::size_t nc = ag.inputs.size();
        s.zf.assign(s.zf0.begin(), s.zf0.end());
        s.zb.assign(s.zb0.begin(), s.zb0.end());
        s.kind.assign(s.kind0.begin(), s.kind0.end());
        s.alpha.resize(n);
        s.color.resize(n * nc);
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t k = r.begin + s.order[j];
            double a = 0.0;
            if (gd.alpha) {
                a = finiteOr0(gd.alpha[k], s.counters);
                if (a < 0.0 || a > 1.0) {
                    ++s.counters.alphaClamped;
                    a = std::min(1.0, std::max(0.0, a));
                }
            }
            const double w = s.weight[j];
            s.alpha[j] = std::min(1.0, a * w);
            double* col = s.color.data() + j * nc; // empty when no colour channel
            for (std::size_t c = 0; c < nc; ++c) {
                const double v =
                    gd.floats[c] ? finiteOr0(gd.floats[c][k], s.counters) : double(gd.uints[c][k]);
                col[c] = v * w;
            }
            if (!(s.kind[j] & detail::kKindHard) && s.alpha[j] >= 1.0) s.zb[j] = s.zf[j];
        }
    }

    // Additive fragments of one surface that land in the same subpixel sum instead of
    // occluding each other: consecutive additive samples with the same depth range and kind
    // become one entry (alpha summed and capped at 1, colour summed).
    void mergeAdditive(PixelScratch& s, int nc) {
        bool any = false;
        for (std::uint32_t j : s.index) any = any || s.additive[j];
        if (!any) return;
        std::size_t w = 0;
        for (std::size_t i = 0; i < s.index.size();) {
            const std::uint32_t j = s.index[i];
            std::size_t e = i + 1;
            if (s.additive[j])
                while (e < s.index.size() && s.additive[s.index[e]] &&
                       s.zf[s.index[e]] == s.zf[j] && s.zb[s.index[e]] == s.zb[j] &&
                       s.kind[s.index[e]] == s.kind[j])
                    ++e;
            if (e == i + 1) {
                s.index[w++] = j;
            } else {
                const std::uint32_t merged = std::uint32_t(s.alpha.size());
                double a = 0.0;
                for (std::size_t q = i; q < e; ++q) a += s.alpha[s.index[q]];
                s.zf.push_back(s.zf[j]);
                // Fragments summing to an opaque log volume: a point at its front, as loadGroup
                // makes every other one (the kernel's hazard would be infinite inside it).
                s.zb.push_back(a >= 1.0 && !(s.kind[j] & detail::kKindHard) ? s.zf[j] : s.zb[j]);
                s.kind.push_back(s.kind[j]);
                s.alpha.push_back(std::min(1.0, a));
                for (int c = 0; c < nc; ++c) {
                    double v = 0.0;
                    for (std::size_t q = i; q < e; ++q)
                        v += s.color[s.index[q] * std::size_t(nc) + std::size_t(c)];
                    s.color.push_back(v);
                }
                s.additive.push_back(0);
                s.index[w++] = merged;
            }
            i = e;
        }
        s.index.resize(w);
    }

    // The common case in one pass straight from the image: samples that are clean (finite depths
    // in order, finite values, alpha in [0, 1], not additive), already sorted, all covering the
    // whole pixel and disjoint. The arithmetic is the general path's (one group,
    // compositeDisjoint); for any other pixel this returns false having written nothing.
    bool overWholePixel(const SampleRange& r, PixelScratch& s, std::vector<Mask>& outMasks,
                        std::vector<float>& outValues) const {
        const float* zf = image_.zFront();
        const float* zb = image_.zBack();
        const Mask* masks = image_.masks();
        const Flags* flags = image_.flags();
        float prevFront = 0.0f, prevBack = 0.0f;
        for (std::size_t k = r.begin; k < r.end(); ++k) {
            if (!(zf[k] <= zb[k]) || !std::isfinite(zf[k]) || !std::isfinite(zb[k])) return false;
            if (!o_.legacy && (effectiveMask(masks[k]) != kMaskFull || isAdditive(flags[k])))
                return false;
            const float front = std::min(zf[k], zb[k]), back = std::max(zf[k], zb[k]);
            if (k > r.begin && (front < prevFront || (front == prevFront && back < prevBack)))
                return false;
            prevFront = front;
            prevBack = back;
        }
        const std::size_t firstValue = outValues.size();
        outValues.resize(firstValue + std::size_t(nout_), 0.0f);
        float* v = outValues.data() + firstValue; // nout_ may be 0: never index an empty vector
        double zNearest = kInf;
        for (std::size_t gi = 0; gi < plan_.groups.size(); ++gi) {
            const AlphaGroup& ag = plan_.groups[gi];
            const GroupData& gd = groupData_[gi];
            const std::size_t nc = ag.inputs.size();
            s.groupColor.assign(nc, 0.0);
            double* col = s.groupColor.data();
            double T = 1.0, alpha = 0.0, zn = kInf, lastZf = 0.0, lastZb = 0.0;
            for (std::size_t k = r.begin; k < r.end(); ++k) {
                const double a = gd.alpha ? double(gd.alpha[k]) : 0.0;
                if (!(a >= 0.0 && a <= 1.0)) return rollBack(outValues, firstValue);
                for (std::size_t c = 0; c < nc; ++c)
                    if (gd.floats[c] && !std::isfinite(gd.floats[c][k]))
                        return rollBack(outValues, firstValue);
                const Flags f = o_.legacy ? 0 : flags[k];
                const double front = std::min(zf[k], zb[k]);
                double back = std::max(zf[k], zb[k]);
                if (!isHardSurface(f) && a >= 1.0) back = front;
                if (k > r.begin && (front < lastZb || (front == lastZf && back == lastZb)))
                    return rollBack(outValues, firstValue);
                lastZf = front;
                lastZb = back;
                if (!(T > 0.0)) continue; // keep checking: an overlap further back changes the path
                if (a > 0.0 && !isMatte(f) && front < zn) zn = front;
                if (!isMatte(f)) {
                    for (std::size_t c = 0; c < nc; ++c)
                        col[c] +=
                            T * (gd.floats[c] ? double(gd.floats[c][k]) : double(gd.uints[c][k]));
                    alpha += T * a;
                }
                T *= 1.0 - a;
            }
            for (std::size_t c = 0; c < nc; ++c) v[ag.outputs[c]] = saturate(col[c]);
            if (ag.alphaOutput >= 0) v[ag.alphaOutput] = float(std::min(1.0, std::max(0.0, alpha)));
            if (int(gi) == plan_.zGroup) zNearest = std::min(zNearest, zn);
        }
        if (plan_.zOutput >= 0) v[plan_.zOutput] = float(zNearest);
        outMasks.push_back(kMaskFull);
        return true;
    }

    static bool rollBack(std::vector<float>& outValues, std::size_t size) {
        outValues.resize(size);
        return false;
    }

    // A transparent black pixel with no depth: what compositing no samples gives.
    void emptyPixel(std::vector<Mask>& outMasks, std::vector<float>& outValues) const {
        outMasks.push_back(kMaskFull);
        outValues.resize(outValues.size() + std::size_t(nout_), 0.0f);
        if (plan_.zOutput >= 0)
            outValues[outValues.size() - std::size_t(nout_) + std::size_t(plan_.zOutput)] =
                float(kInf);
    }

    // Where each alpha group's inputs live in the image.
    struct GroupData {
        const float* alpha = nullptr;
        std::vector<const float*> floats;        // per input, null for a Uint channel
        std::vector<const std::uint32_t*> uints; // per input, null unless Uint
    };

    const DeepImage& image_;
    const FlattenOptions& o_;
    Plan plan_;
    int nout_;
    std::vector<GroupData> groupData_;
};

} // namespace

FlatImage flatten(const DeepImage& image, const FlattenOptions& options, FlattenStats* stats) {
    FlatImage out(image.dataWindow(), image.displayWindow(), flattenChannelNames(image, options));
    if (stats) *stats = {};
    if (image.width() == 0 || image.height() == 0) return out;
    detail::flattenRows(image, options, image.dataWindow().min.y, image.dataWindow().max.y, out,
                        stats);
    return out;
}

std::vector<std::string> flattenChannelNames(const DeepImage& image,
                                             const FlattenOptions& options) {
    return Flattener(image, options).plan().names;
}

void detail::flattenRows(const DeepImage& image, const FlattenOptions& options, int firstRow,
                         int lastRow, FlatImage& out, FlattenStats* stats) {
    Flattener flattener(image, options);
    const Plan& plan = flattener.plan();
    const int nout = flattener.outputCount();
    const int width = image.width(), height = image.height();
    if (width == 0 || height == 0 || lastRow < firstRow) return;
    // Rows of the image (from 0) that are output, and where they land in `out`.
    const int rowBegin = firstRow - image.dataWindow().min.y;
    const int rowEnd = lastRow - image.dataWindow().min.y + 1;
    const std::size_t outShift =
        std::size_t(firstRow - out.dataWindow().min.y) * std::size_t(width);
    auto outIndex = [&](int y, int x) {
        return outShift + std::size_t(y - rowBegin) * std::size_t(width) + std::size_t(x);
    };

    const double filterWidth =
        options.filterWidth > 0.0f ? options.filterWidth : defaultFilterWidth(options.filter);
    const bool box = options.filter == PixelFilter::Box && filterWidth <= 1.0;
    tbb::enumerable_thread_specific<PixelScratch> scratch;

    // Per row: the subpixel groups of its pixels (kept for the filter pass unless box).
    struct Row {
        std::vector<Mask> masks;
        std::vector<float> values;
        std::vector<std::uint32_t> first; // width + 1 group offsets
        bool finite = true;               // every value but Z is finite
    };
    std::vector<Row> rows(box ? 0 : std::size_t(height));

    detail::ProgressReporter progress(options.progress, std::size_t(rowEnd - rowBegin));
    auto flattenRows = [&](const tbb::blocked_range<int>& range) {
        PixelScratch& s = scratch.local();
        Row local;
        std::vector<double> coverage;
        for (int y = range.begin(); y != range.end(); ++y) {
            // Rows outside the output are flattened only as the filter's neighbours: what they
            // repair is counted by the block that outputs them.
            const bool output = y >= rowBegin && y < rowEnd;
            if (output && !progress.step()) return;
            const Counters before = s.counters;
            Row& row = box ? local : rows[std::size_t(y)];
            row.masks.clear();
            row.values.clear();
            row.first.assign(1, 0);
            for (int x = 0; x < width; ++x) {
                const std::size_t p = std::size_t(y) * std::size_t(width) + std::size_t(x);
                if (box && image.sampleCount(p) == 0) {
                    // Transparent black (the planes start at 0) at infinite depth.
                    if (plan.zOutput >= 0)
                        out.plane(plan.zOutput)[outIndex(y, x)] =
                            std::numeric_limits<float>::infinity();
                    continue;
                }
                flattener.pixel(p, s, row.masks, row.values);
                if (!box) {
                    row.first.push_back(std::uint32_t(row.masks.size()));
                    continue;
                }
                // Box: the coverage-weighted sum of this pixel's groups, the only ones in the row.
                const std::size_t ng = row.masks.size();
                coverage.resize(ng);
                for (std::size_t g = 0; g < ng; ++g) coverage[g] = double(bitCount(row.masks[g]));
                for (int c = 0; c < nout; ++c) {
                    const float* v = &row.values[std::size_t(c)];
                    double sum = 0.0;
                    if (c == plan.zOutput)
                        sum = v[(ng - 1) * std::size_t(nout)]; // every group holds the pixel's Z
                    else
                        for (std::size_t g = 0; g < ng; ++g)
                            sum += double(v[g * std::size_t(nout)]) * coverage[g] / 64.0;
                    out.plane(c)[outIndex(y, x)] = c == plan.zOutput ? float(sum) : saturate(sum);
                }
                row.masks.clear();
                row.values.clear();
            }
            if (!output) s.counters = before;
            if (box) continue;
            row.finite = true;
            for (std::size_t i = 0; i < row.values.size(); ++i)
                if (int(i % std::size_t(nout)) != plan.zOutput && !std::isfinite(row.values[i]))
                    row.finite = false;
        }
    };

    auto run = [&] {
        // The box filter needs only the output rows; a wider one also their neighbours.
        if (box)
            tbb::parallel_for(tbb::blocked_range<int>(rowBegin, rowEnd, 4), flattenRows);
        else
            tbb::parallel_for(tbb::blocked_range<int>(0, height, 4), flattenRows);
        if (box || progress.cancelled()) return;
        const SubpixelWeights w = subpixelWeights(options.filter, filterWidth);
        // Per neighbour, the subpixels of nonzero weight: adding a zero weight changes no sum.
        const int side = 2 * w.radius + 1;
        std::vector<Mask> nonzero(std::size_t(side * side), 0);
        for (int k = 0; k < side * side; ++k)
            for (int b = 0; b < 64; ++b)
                if (w.weights[std::size_t(k * 64 + b)] != 0.0)
                    nonzero[std::size_t(k)] |= Mask(1) << b;
        tbb::parallel_for(
            tbb::blocked_range<int>(rowBegin, rowEnd, 4),
            [&](const tbb::blocked_range<int>& range) {
                std::vector<double> acc(static_cast<std::size_t>(nout), 0.0);
                for (int y = range.begin(); y != range.end(); ++y)
                    for (int x = 0; x < width; ++x) {
                        std::fill(acc.begin(), acc.end(), 0.0);
                        double z = kInf;
                        for (int oy = -w.radius; oy <= w.radius; ++oy) {
                            const int ny = y + oy;
                            if (ny < 0 || ny >= height) continue;
                            const Row& row = rows[std::size_t(ny)];
                            for (int ox = -w.radius; ox <= w.radius; ++ox) {
                                const int nx = x + ox;
                                if (nx < 0 || nx >= width) continue;
                                const double* wt = w.at(ox, oy);
                                const Mask live =
                                    nonzero[std::size_t((oy + w.radius) * side + ox + w.radius)];
                                // Finite values under zero weight add exact zeros: skip them.
                                if (!live && row.finite) continue;
                                for (std::uint32_t g = row.first[std::size_t(nx)];
                                     g < row.first[std::size_t(nx) + 1]; ++g) {
                                    const Mask m = row.masks[g];
                                    double gw = 0.0;
                                    if (m == kMaskFull)
                                        gw = w.total(ox, oy);
                                    else
                                        for (Mask b = m & live; b; b &= b - 1)
                                            gw += wt[__builtin_ctzll(b)];
                                    if (gw == 0.0 && row.finite) continue;
                                    const float* v =
                                        &row.values[std::size_t(g) * std::size_t(nout)];
                                    for (int c = 0; c < nout; ++c)
                                        if (c != plan.zOutput) acc[std::size_t(c)] += gw * v[c];
                                    if (plan.zOutput >= 0 && gw != 0.0 && ox == 0 && oy == 0)
                                        z = v[plan.zOutput];
                                }
                            }
                        }
                        const std::size_t p = outIndex(y, x);
                        for (int c = 0; c < nout; ++c)
                            out.plane(c)[p] =
                                c == plan.zOutput ? float(z) : saturate(acc[std::size_t(c)]);
                    }
            });
    };
    if (options.threads > 0)
        tbb::task_arena(options.threads).execute(run);
    else
        run();
    progress.throwIfCancelled("flatten");

    Counters total;
    for (const auto& s : scratch) {
        total.samples += s.counters.samples;
        total.nonFinite += s.counters.nonFinite;
        total.alphaClamped += s.counters.alphaClamped;
        total.badDepths += s.counters.badDepths;
    }
    if (stats) {
        stats->samples += total.samples;
        stats->nonFiniteValues += total.nonFinite;
        stats->alphaClamped += total.alphaClamped;
        stats->badDepths += total.badDepths;
    } else if (total.nonFinite || total.alphaClamped || total.badDepths) {
        logWarning("flatten: sanitised " + std::to_string(total.nonFinite) +
                   " non-finite value(s), " + std::to_string(total.alphaClamped) +
                   " alpha(s) outside [0,1], " + std::to_string(total.badDepths) + " bad depth(s)");
    }
}

} // namespace deep

int deep::detail::filterReachRows(const FlattenOptions& options) {
    const double filterWidth =
        options.filterWidth > 0.0f ? options.filterWidth : defaultFilterWidth(options.filter);
    if (options.filter == PixelFilter::Box && filterWidth <= 1.0) return 0;
    return subpixelWeights(options.filter, filterWidth).radius;
}
