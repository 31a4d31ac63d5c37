// The per-pixel engine behind collapse() and TileAccumulator (collapse.h states the rules).
// Internal to the library. One PixelCollapser per thread; it keeps its buffers between pixels,
// so steady-state collapsing allocates nothing.
//
//   cluster_form.cpp   total order, keys, layering rule, the final layering check
//   cluster_value.cpp  per-subpixel composites of a cluster, its stored values, value refinement
//   cluster_merge.cpp  the sample limit K: greedy merges measured with the exact kernel
//   cluster_queue.cpp  the sample limit K: a queue ranked by an estimate, the kernel at the top
//   pixel_collapse.cpp the pipeline for one pixel
#pragma once

#include "composite_kernel.h"

#include <deep/channel.h>
#include <deep/collapse.h>
#include <deep/flags.h>
#include <deep/mask.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace deep::detail {

constexpr std::uint64_t kNoId = ~std::uint64_t(0);

/// What a hit carries: `alphaCount` alphas and values, each value composited under one alpha
/// (or none: pure emission). Types decide how computed values are rounded (half channels hold
/// half values).
struct HitLayout {
    int alphaCount = 0;
    std::vector<int> valueAlpha; ///< per value: index of its alpha, or -1
    std::vector<ChannelType> alphaType, valueType;
    int valueCount() const { return int(valueAlpha.size()); }
    int outputCount() const { return alphaCount + valueCount(); }
};

/// One pixel's hits, structure of arrays, filled by the caller.
struct PixelHits {
    std::vector<Mask> mask; ///< as given: 0 = the whole pixel (legacy)
    std::vector<float> zf, zb;
    std::vector<Flags> flags;
    std::vector<std::uint64_t> id; ///< kNoId: none
    std::vector<float> normal;     ///< 3 per hit; (0, 0, 0) = none
    std::vector<float> alpha;      ///< alphaCount per hit
    std::vector<float> value;      ///< valueCount per hit
    std::size_t size() const { return zf.size(); }
    void clear();
};

/// Collapsed samples, appended by PixelCollapser::collapse.
struct PixelSamples {
    std::vector<Mask> mask;
    std::vector<float> zf, zb;
    std::vector<Flags> flags;
    std::vector<float> alpha, value;   ///< alphaCount / valueCount per sample
    std::vector<std::uint32_t> source; ///< hit whose UINT values and id the sample carries
    std::size_t size() const { return zf.size(); }
    void clear();
};

struct PixelStats {
    std::uint64_t copied = 0, repairs = 0, merges = 0, overLimit = 0;
    double maxMergeCost = 0.0;
};

// --- Shared by the engine's files ---

/// The work one pixel has cost so far, in the kernel's steps (WorkLimits::maxStepsPerPixel): the
/// kernel adds its compositing steps to the same count, the engine adds its comparisons and
/// subpixel visits. Past the limit, add() (or the kernel) throws StepLimitExceeded.
class WorkMeter {
public:
    explicit WorkMeter(KernelScratch& kernel) : kernel_(kernel) {}
    void start(std::uint64_t limit) {
        kernel_.steps = 0;
        kernel_.stepLimit = limit;
    }
    void add(std::uint64_t n) {
        kernel_.steps += n;
        if (kernel_.stepLimit && kernel_.steps > kernel_.stepLimit)
            throw StepLimitExceeded{kernel_.stepLimit};
    }
    std::uint64_t steps() const { return kernel_.steps; }

private:
    KernelScratch& kernel_;
};

/// Thrown by PixelCollapser::collapse when the hits' covered subpixels pass
/// WorkLimits::maxPiecesPerPixel (before any work).
struct PieceLimitExceeded {
    std::uint64_t limit;
};

/// Alpha groups for the kernel: each alpha with the values composited under it, and one group
/// for values without alpha.
struct GroupPlan {
    std::vector<int> alpha;               ///< alpha index per group, -1 = emission only
    std::vector<std::vector<int>> values; ///< value indices per group
    explicit GroupPlan(const HitLayout& layout);
};

/// Samples in the kernel's form (double, per alpha group; log samples of alpha 1 as points).
struct KernelInput {
    struct Group {
        std::vector<double> zb, alpha, color;
        int colorCount = 0;
    };
    std::vector<double> zf;
    std::vector<std::uint8_t> kind;
    std::vector<Group> groups;

    void reset(const GroupPlan& plan, std::size_t n);
    /// Sample i. With `holdout` false a matte sample composites like any other: a cluster of
    /// mattes stores how much its hits hold out (what the kernel would report as matte is 0).
    void set(const GroupPlan& plan, std::size_t i, float zf, float zb, Flags flags,
             const float* alpha, const float* value, bool holdout);
    SampleSet sampleSet(std::size_t group) const;
};

/// A cluster's hit (by position in the total order) and the part of its mask in the cluster.
struct Member {
    std::uint32_t position;
    Mask mask;
};

/// A pixel's hits in the total order.
struct OrderedHits {
    std::vector<std::uint32_t> hit; ///< hit index of each position
    std::vector<Mask> mask;         ///< effective mask (0 became full)
    std::vector<std::uint8_t> legacy;
    std::vector<float> zf, zb;
    std::vector<Flags> flags;
    std::vector<std::uint64_t> id;
    std::vector<float> normal; ///< 3 per position
    std::vector<float> alpha, value;
    KernelInput kernel;
    std::size_t size() const { return hit.size(); }
};

/// Clusters as member lists in one pool.
struct ClusterList {
    struct Entry {
        std::uint32_t begin = 0, count = 0; ///< members pool[begin, begin + count), by position
        Flags flags = 0;
    };
    std::vector<Member> pool;
    std::vector<Entry> clusters;
    void clear() {
        pool.clear();
        clusters.clear();
    }
    const Member* members(std::size_t c) const { return pool.data() + clusters[c].begin; }
};

/// Stored samples of clusters, structure of arrays (resizing keeps capacity: no allocation in
/// steady state).
struct SampleTable {
    std::vector<Mask> mask;
    std::vector<float> zf, zb;
    std::vector<Flags> flags;
    std::vector<std::uint32_t> anchor; ///< first position of the cluster's hits
    std::vector<float> alpha, value;   ///< alphaCount / valueCount per sample
    int alphaCount = 0, valueCount = 0;
    std::size_t size() const { return zf.size(); }
    void resize(std::size_t n);
    float* alphaAt(std::size_t i) { return alpha.data() + i * std::size_t(alphaCount); }
    const float* alphaAt(std::size_t i) const { return alpha.data() + i * std::size_t(alphaCount); }
    float* valueAt(std::size_t i) { return value.data() + i * std::size_t(valueCount); }
    const float* valueAt(std::size_t i) const { return value.data() + i * std::size_t(valueCount); }
    /// Copies sample `from` of `src` to sample `to`.
    void copy(std::size_t to, const SampleTable& src, std::size_t from);
};

/// Per-subpixel composites and stored values of clusters.
class ClusterValues {
public:
    ClusterValues(const HitLayout& layout, const GroupPlan& plan);

    /// Composites samples index[0..n) (ascending depth) of `in`: alphas then values, outputCount().
    void composite(const KernelInput& in, const std::uint32_t* index, std::size_t n, double* out);

    /// The subpixel groups of members[0..n) (subpixels that see the same members) and each
    /// group's composite; results in groupMask() / groupValue(g).
    void groups(const OrderedHits& hits, const Member* members, std::size_t n);
    std::size_t groupCount() const { return groupMask_.size(); }
    Mask groupMask(std::size_t g) const { return groupMask_[g]; }
    const double* groupValue(std::size_t g) const { return &groupValue_[g * std::size_t(nout_)]; }

    /// The stored sample of members[0..n) (sorted by position), with `flags`, into out[i].
    /// `mean`, when given, is their storedMean() (alphas then values), already known.
    void sample(const OrderedHits& hits, const Member* members, std::size_t n, Flags flags,
                SampleTable& out, std::size_t i, const float* mean = nullptr);

    /// The current groups' mean over the covered subpixels, rounded as the channels store it:
    /// alphaCount values into `alpha`, valueCount into `value`.
    void storedMean(float* alpha, float* value);

    /// Per covered subpixel of members[0..n), in increasing bit order: the members' depth range
    /// there and their composite (2 + outputCount() doubles), appended to `out`.
    void subpixels(const OrderedHits& hits, const Member* members, std::size_t n,
                   std::vector<double>& out);

    /// Rounds a mean of composites as channel c stores it.
    float stored(int c, double v) const;

    /// The kernel scratch every composite of this object uses (its step count is the pixel's
    /// WorkMeter).
    KernelScratch& kernelScratch() { return scratch_; }

private:
    bool disjointGroups(const Member* members, std::size_t n);
    void groupValues(const OrderedHits& hits);
    // Group g's members (positions, ascending).
    const std::uint32_t* groupList(std::size_t g) const {
        return disjoint_ ? &groupHit_[g] : bitList_[groupFirst_[g]].data();
    }
    std::size_t groupListSize(std::size_t g) const {
        return disjoint_ ? 1 : bitList_[groupFirst_[g]].size();
    }
    const HitLayout& layout_;
    const GroupPlan& plan_;
    int nout_;
    KernelScratch scratch_;
    std::vector<double> color_;
    std::vector<Mask> groupMask_;
    std::vector<int> groupFirst_, bits_;
    std::vector<double> groupValue_, weight_;
    std::vector<std::uint32_t> bitList_[kSubpixelCount];
    std::uint64_t bitHash_[kSubpixelCount] = {};
    // The members' subpixels are disjoint: group g is one member, groupHit_[g] its position.
    bool disjoint_ = false;
    std::vector<std::uint32_t> groupHit_;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> byHash_; // (hash, member)
};

/// Forms clusters from the ordered hits `positions` (ascending) by the keys and the layering rule.
class ClusterFormer {
public:
    void form(const OrderedHits& hits, const CollapseOptions& options, ClusterList& out,
              WorkMeter& meter);
    /// Splits every pair of clusters that breaks the layering rule back into single members,
    /// until none does; returns the number of clusters split.
    std::uint64_t enforceLayering(const OrderedHits& hits, ClusterList& clusters, WorkMeter& meter);

private:
    std::vector<float> subLo_, subHi_;   // 64 per cluster: member depth range per subpixel
    std::vector<std::uint8_t> subCount_; // 64 per cluster: members per subpixel (saturating)
    std::vector<Mask> mask_, opaque_;    // opaque_: subpixels where a member is opaque
    std::vector<float> lo_, hi_, zbMin_;
    std::vector<std::uint32_t> anchor_, open_, order_, assign_, count_;
    std::vector<std::uint32_t> joined_; // the last hit that joined each cluster (its anchor: none)
    // form(): each cluster's depth tolerance (that of its nearest depth) and its anchor's keys,
    // kept beside it so the sweep over the open clusters reads them directly.
    std::vector<double> tol_;
    std::vector<Flags> keyFlags_;
    std::vector<std::uint64_t> keyId_;
    std::vector<std::uint8_t> split_;
    ClusterList copy_;
    // form(), from kNeighboursFrom to kNeighbourClusters clusters a pixel: as bitsets of cluster
    // indices, the clusters covering each subpixel and those sharing a subpixel with each cluster.
    static constexpr std::size_t kNeighbourWords = 2, kNeighbourClusters = 64 * kNeighbourWords;
    static constexpr std::size_t kNeighboursFrom = 24;
    using ClusterSet = std::array<std::uint64_t, kNeighbourWords>;
    std::array<ClusterSet, kSubpixelCount> cover_{};
    std::vector<ClusterSet> neighbours_;
};

/// Splits clusters whose per-subpixel composites spread beyond the colour or alpha tolerance.
/// Per output cluster kept whole (hasMean), its stored mean (outputCount() floats at mean).
struct RefineScratch {
    std::vector<double> tol, lo, hi;
    std::vector<Mask> mask;
    std::vector<std::uint8_t> hasMean;
    std::vector<float> mean;
    const float* meanOf(std::size_t c, int nout) const {
        return hasMean[c] ? &mean[c * std::size_t(nout)] : nullptr;
    }
};
void refineByValue(const OrderedHits& hits, const CollapseOptions& options, const HitLayout& layout,
                   ClusterValues& values, const ClusterList& in, ClusterList& out,
                   RefineScratch& s);

/// The sample limit: merges until at most `limit` samples remain (or no pair may merge).
class LimitMerger {
public:
    LimitMerger(const HitLayout& layout, const GroupPlan& plan);
    /// `samples` are the clusters' stored samples (same order as `clusters`); both are updated.
    /// Returns the sum of the measured costs; `merges` counts them.
    double merge(const OrderedHits& hits, ClusterValues& values, ClusterList& clusters,
                 SampleTable& samples, long limit, std::uint64_t& merges, WorkMeter& meter);

private:
    struct Candidate {
        std::uint32_t a, b;
        double cost, tie;
        std::uint32_t epoch; // when measured; 0 = not yet
        bool hard;           // the merged sample's interpolation when a and b differ in it
    };
    bool before(std::uint32_t a, std::uint32_t b) const;
    bool stale(const Candidate& c) const;
    void measure(const OrderedHits& hits, ClusterValues& values, const ClusterList& clusters,
                 Candidate& c, std::uint32_t epoch);
    double accept(const OrderedHits& hits, ClusterValues& values, ClusterList& clusters,
                  const Candidate& c, std::uint32_t& epoch);
    void pushNeighbours(const OrderedHits& hits, ClusterValues& values, const ClusterList& clusters,
                        std::size_t position, std::uint32_t epoch);
    void rebuildSubpixel(ClusterValues& values, int s);
    void classifySubpixels(ClusterValues& values);
    const double* subpixelEntry(std::uint32_t k, int s) const;
    double evaluate(const OrderedHits& hits, ClusterValues& values, const ClusterList& clusters,
                    std::uint32_t a, std::uint32_t b, Flags flags, double& tie);
    void buildMerged(const OrderedHits& hits, ClusterValues& values, const ClusterList& clusters,
                     std::uint32_t a, std::uint32_t b, Flags flags);
    bool layeredChange(int s, std::uint32_t a, std::uint32_t b, Flags flags, double* delta) const;
    void makeCandidates(bool mixed);
    const double* lookup(std::size_t& seen);

    const HitLayout& layout_;
    const GroupPlan& plan_;
    int nout_;
    std::vector<int> groupOf_; // output channel -> its alpha group
    SampleTable* samples_ = nullptr;
    WorkMeter* meter_ = nullptr;
    std::uint32_t slot_ = 0; // kernel slot of the candidate merged sample
    std::vector<std::uint8_t> alive_;
    KernelInput kernel_;
    // Per sample: its per-subpixel ranges and composites (ClusterValues::subpixels) in subPool_.
    std::vector<std::size_t> subBegin_;
    std::vector<double> subPool_, mergedSub_;
    // Per subpixel: the samples covering it in depth order, its current composite, and for a
    // layered subpixel (samples pairwise apart in depth) the transmittance in front of each
    // position (per group) and the composite from each position back (per output channel).
    std::vector<std::uint32_t> cover_[kSubpixelCount];
    std::vector<double> front_[kSubpixelCount], back_[kSubpixelCount];
    bool layered_[kSubpixelCount] = {};
    std::vector<std::uint32_t> rank_; // per subpixel and sample: its position in cover_ there
    std::size_t rankStride_ = 0;
    // Subpixels with equal cover lists have equal states and equal changes for any candidate:
    // each is measured once, at its class's first subpixel.
    std::uint64_t coverHash_[kSubpixelCount] = {};
    std::uint8_t coverClass_[kSubpixelCount] = {};
    bool stale_[kSubpixelCount] = {}; // cover list changed since its state was built
    std::vector<double> classDelta_;
    std::vector<double> result_;         // 64 * nout
    std::vector<std::uint32_t> changed_; // per subpixel: epoch of its last change
    std::vector<Candidate> candidates_, previous_, heap_;
    std::vector<std::uint32_t> depthOrder_; // alive samples in depth order (the lazy phase)
    std::vector<Member> merged_;
    SampleTable mergedSample_;
    std::vector<std::uint32_t> index_, order_;
    std::vector<std::pair<Flags, std::uint32_t>> classes_;
    std::vector<std::vector<std::uint32_t>> seenLists_;
    std::vector<std::uint64_t> seenHash_;
    std::vector<double> seenResults_, delta_;
};

/// Scratch that grows without initialising (large per-pixel tables written before they are read).
template <typename T>
class RawBuffer {
public:
    void ensure(std::size_t n) {
        if (n > size_) {
            data_.reset(new T[n]);
            size_ = n;
        }
    }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }

private:
    std::unique_ptr<T[]> data_;
    std::size_t size_ = 0;
};

/// The sample limit by a priority queue (CollapseSearch::Queue), near-linear in the samples:
/// same-flags neighbours in depth order, ranked lazily by the change of the box-filtered pixel,
/// measured with the kernel where few samples share the subpixels and otherwise estimated from
/// the transmittance in front and what the merge moves within its own depth range (per-subpixel
/// Fenwick trees of optical depth); near K every pair, measured exactly. A merged sample's
/// per-subpixel composite comes from the two samples' (front over back; where they meet the
/// kernel on their hits while there are few, else on the two composites), not from all the hits.
class QueueMerger {
public:
    QueueMerger(const HitLayout& layout, const GroupPlan& plan);
    /// As LimitMerger::merge. `clusters` keeps one entry per sample (its member lists are not
    /// merged: nothing reads them after the limit).
    double merge(ClusterValues& values, const OrderedHits& hits, ClusterList& clusters,
                 SampleTable& samples, long limit, std::uint64_t& merges, WorkMeter& meter);

private:
    struct Candidate {
        std::uint32_t a, b;   // a < b
        std::uint32_t va, vb; // versions of a and b when made (a merge bumps them)
        double cost, span;
        std::uint32_t scored; // merges done when scored
        bool exact, hard;
        // Per case of a subpixel (a alone, b alone, both): the merge's own change of every
        // channel there (3 x outputCount() values at deltaPool_[deltaAt]) and the opacity it
        // moves past a depth.
        std::uint32_t deltaAt;
        double moved[3];
    };
    static bool worse(const Candidate& x, const Candidate& y);
    bool before(std::uint32_t a, std::uint32_t b) const;
    bool valid(const Candidate& c) const;
    void buildMerged(ClusterValues& values, std::uint32_t a, std::uint32_t b, Flags flags);
    void prepare(Candidate& c);
    void estimate(Candidate& c);
    void measure(ClusterValues& values, Candidate& c);
    double exactCost(ClusterValues& values, std::uint32_t a, std::uint32_t b, Flags flags);
    void push(ClusterValues& values, std::uint32_t a, std::uint32_t b);
    void pushAround(ClusterValues& values, std::size_t position);
    void accept(ClusterValues& values, const Candidate& c);
    void fenwickAdd(std::vector<double>& tree, Mask mask, std::uint32_t slot, double v);
    void fenwickSum(const std::vector<double>& tree, std::uint32_t count, double* out) const;
    void placeInTrees(std::uint32_t k, double sign);
    void enterExact(ClusterValues& values, bool mixed);
    bool tracked(const Candidate& c) const;
    void track(Mask oldA, Mask oldB, std::uint32_t a, std::uint32_t b);
    void refreshSubpixels(ClusterValues& values);

    const HitLayout& layout_;
    const GroupPlan& plan_;
    int nout_;
    std::vector<int> groupOf_; // output channel -> its alpha group
    SampleTable* samples_ = nullptr;
    WorkMeter* meter_ = nullptr;
    std::uint32_t n_ = 0, slot_ = 0, done_ = 0;
    std::size_t exactFrom_ = 0, fullFrom_ = 0; // the exact phase, and every pair re-measured
    std::size_t exactWork_ = 0;                // before it: exact where subpixels hold this few
    bool exactPhase_ = false;
    std::vector<std::uint8_t> alive_;
    std::vector<std::uint32_t> version_;
    bool twoVolumes(const double* f, const double* k, double* out) const;
    static std::size_t entryIndex(std::uint32_t k, int s) {
        return std::size_t(k) * kSubpixelCount + std::size_t(s);
    }

    // Per sample and subpixel (entryIndex): its entry (lo, hi, composite) in subPool_, and the
    // hits there (offset into hitPool_ and count; kNoList once there are many) in entryHits_.
    const OrderedHits* hits_ = nullptr;
    RawBuffer<double> subPool_;
    RawBuffer<std::uint32_t> entryHits_;
    std::vector<double> mergedSub_, entries_;
    std::vector<std::uint32_t> hitPool_, mergedHits_, mergedHitPool_;
    SampleTable mergedSample_;
    std::vector<double> deltaPool_;
    std::vector<double> tau_; // per sample: optical depth of its stored (largest) alpha
    // Per subpixel, Fenwick trees over the samples in Z order and in ZBack order (a merged sample
    // takes the slot of the one its Z, or ZBack, came from), holding tau_ where a sample covers.
    std::vector<float> zfSorted_, zbSorted_;
    std::vector<std::uint32_t> zfSlot_, zbSlot_;
    std::vector<double> byZf_, byZb_;
    std::vector<std::uint32_t> order_; // alive samples in depth order
    std::vector<Candidate> heap_;
    // Exact phase: the samples' kernel form, per subpixel its cover list and composite, and the
    // classes of subpixels with equal cover lists (measured once).
    KernelInput kernel_, pair_;
    std::vector<std::uint32_t> cover_[kSubpixelCount];
    std::uint8_t coverClass_[kSubpixelCount] = {}, classSize_[kSubpixelCount] = {};
    std::uint32_t coverCount_[kSubpixelCount] = {};
    Mask trackedMask_ = 0; // subpixels whose cover_ and result_ are kept (all in the exact phase)
    Mask stale_ = 0;       // tracked subpixels whose result_ is out of date
    bool uniform_ = false; // every sample covers the whole pixel: one class (subpixel 0)
    std::uint32_t trackedLimit() const { return std::uint32_t(exactWork_); }
    std::vector<double> result_, after_, delta_, combined_;
    std::vector<std::uint32_t> index_;
};

/// Runs collapser.collapse(hits, out, stats) and turns its work-limit exceptions into the Error
/// that names pixel (x, y) ("collapse: pixel (x, y): N samples overlap and ...").
class PixelCollapser;
std::uint32_t collapsePixel(PixelCollapser& collapser, const PixelHits& hits, PixelSamples& out,
                            PixelStats& stats, int x, int y);

class VolumeBinner;

/// The whole pipeline for one pixel.
class PixelCollapser {
public:
    PixelCollapser(const HitLayout& layout, const CollapseOptions& options);
    ~PixelCollapser();
    PixelCollapser(const PixelCollapser&) = delete; // members refer to each other
    PixelCollapser& operator=(const PixelCollapser&) = delete;
    /// Collapses `hits`, appends the samples to `out` sorted by (Z, ZBack), returns their number.
    /// Over the options' WorkLimits: throws PieceLimitExceeded or StepLimitExceeded (the caller
    /// names the pixel); `out` may then hold part of the pixel.
    std::uint32_t collapse(const PixelHits& hits, PixelSamples& out, PixelStats& stats);

private:
    void order(const PixelHits& hits);
    bool isValid(const PixelHits& hits, std::size_t i) const;
    /// valid[i] = isValid(hits, i) for every hit, with NA alphas and NV values known (-1: the
    /// layout's).
    template <int NA, int NV>
    void validate(const PixelHits& hits, std::vector<std::uint8_t>& valid) const;
    HitLayout layout_;
    CollapseOptions options_;
    GroupPlan plan_;
    OrderedHits ordered_;
    ClusterValues values_;
    WorkMeter meter_;
    ClusterFormer former_;
    LimitMerger merger_;
    QueueMerger queue_;
    ClusterList formed_, refined_;
    SampleTable samples_;
    std::vector<std::uint32_t> keep_, copied_, sortIndex_;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> depthKeys_,
        depthScratch_; ///< (Z, ZBack) key, hit
    /// From this many hits the order sorts by radix (fewer: std::sort, the same order).
    static constexpr std::size_t kRadixOrderFrom = 96;
    RefineScratch refine_;
    // The volume pre-pass of K (volume_bins.h): its hits, and each one's hit of the input.
    std::unique_ptr<VolumeBinner> binner_;
    PixelHits binned_;
    std::vector<std::uint32_t> binnedSource_;
    std::vector<std::uint8_t> valid_;
};

} // namespace deep::detail
