// Pre-clusters: one pixel's point surface hits folded, as they arrive, into the clusters the
// collapse would form of them, so that it sees a handful of samples instead of every camera
// ray's hit. A hit joins a pre-cluster of the same flags (a plain hard surface, no matte) and id
// when their subpixels are disjoint and the pre-cluster stays within the collapse's keys: its
// depth range within the depth tolerance of its nearest depth, every tolerance-checked channel
// (alpha, colour) within its tolerance. At the end of the pixel a pre-cluster of several hits
// becomes one hit over its subpixels and depth range, with its hits' alpha and values averaged
// over its subpixels (what the collapse stores for such a cluster). At the end of the pixel,
// pre-clusters within the depth tolerance of one another form groups. A group whose pre-clusters
// of one key have disjoint subpixels, whose keys' depth ranges are apart, and that no other hit
// of the pixel comes within the depth tolerance of is clustered here the way the collapse's
// sweep would (in depth order, each hit into the first cluster of its key within the tolerance):
// those clusters go to the collapse as one hit each, which it keeps as they are. Every other group
// gives its hits to the collapse unchanged. So the collapse forms the clusters it would have formed
// from the hits, and the output stays the same (docs/renderer.md, "Performance", has the argument).
// Volumes, mattes, thick or invalid hits are never folded. Only for a collapse with a depth
// tolerance > 0, no normal key and no sample limit.
#pragma once

#include <deep/collapse.h>
#include <deep/sample_accumulator.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace render {

class HitPreclusters {
public:
    /// Sets the keys from `options` for hits of `valueCount` values; folding only when `enable`
    /// and the options allow it (see the header comment). Empties the pre-clusters.
    void configure(const deep::CollapseOptions& options, int valueCount, bool enable);
    bool enabled() const { return enabled_; }
    /// A hit of the current pixel (x, y) (its values are read now): folded into a pre-cluster,
    /// or, when it cannot be folded, added to `acc` at once.
    void add(deep::TileAccumulator& acc, int x, int y, const deep::Hit& hit);
    /// Ends the current pixel (x, y): its pre-clusters (or their hits) go to `acc`.
    void flush(deep::TileAccumulator& acc, int x, int y);
    /// Hits added to `acc` fewer than given, since configure().
    std::uint64_t saved() const { return saved_; }

private:
    bool foldable(const deep::Hit& hit) const;
    bool joins(std::size_t c, const deep::Hit& hit) const;
    void fold(const deep::Hit& hit);
    bool near(double lo1, double hi1, double lo2, double hi2) const;
    std::uint32_t root(std::uint32_t c);
    std::size_t emitHit(deep::TileAccumulator& acc, int x, int y, std::size_t i);
    void emitMean(deep::TileAccumulator& acc, int x, int y, const deep::Hit& shape,
                  const double* sum, double weight);
    std::size_t emitGroup(deep::TileAccumulator& acc, int x, int y, const std::uint32_t* hits,
                          std::size_t n);
    struct Cluster;
    deep::Hit shapeOf(deep::Mask mask, float lo, float hi, const Cluster& key,
                      std::uint32_t first) const;

    bool enabled_ = false;
    int valueCount_ = 0;
    bool byId_ = false, depthRelative_ = false;
    double depthTol_ = 0.0;
    bool alphaKey_ = false, colorKey_ = false;
    double alphaTol_ = 0.0, colorTol_ = 0.0;
    std::uint64_t saved_ = 0;

    struct Cluster {
        deep::Mask mask = 0;
        float lo = 0, hi = 0;
        deep::Flags flags = 0;
        bool hasId = false;
        std::uint32_t id = 0;
        std::uint32_t first = 0;             // its first hit in folded_
        std::uint32_t count = 0, weight = 0; // hits, subpixels
    };
    std::vector<Cluster> clusters_;
    std::vector<double> sum_;     // valueCount + 1 a pre-cluster: weighted sums, alpha last
    std::vector<double> lo_, hi_; // valueCount + 1 a pre-cluster: the channels' ranges
    std::vector<float> out_;      // one flushed pre-cluster's values
    std::size_t last_ = 0;        // the pre-cluster the previous hit joined
    // The pixel's folded hits (a pre-cluster may be given back as them) and the hits not folded.
    struct Folded {
        deep::Mask mask;
        float z, alpha;
        std::uint32_t cluster;
        bool hasNormal;
    };
    std::vector<Folded> folded_;
    std::vector<float> foldedValues_, foldedNormals_; // valueCount / 3 a folded hit
    struct Range {
        float lo, hi;
    };
    std::vector<Range> passed_;
    // flush(): groups of pre-clusters (union-find) and the sweep over a group's hits.
    struct Group {
        float lo = 0, hi = 0;
        std::uint32_t clusters = 0;
        bool exact = true; // per key disjoint subpixels, keys apart, alone in depth
    };
    std::vector<std::uint32_t> parent_, order_, rootOf_, start_, members_;
    std::vector<Group> groups_;
    std::vector<std::pair<float, std::uint32_t>> byDepth_;
    struct Formed {
        float lo, hi;
        deep::Mask mask;
        std::uint32_t first, count, weight, key;
    };
    struct Key { // one key's pre-clusters in a group
        std::uint32_t group;
        deep::Flags flags;
        bool hasId;
        std::uint32_t id;
        deep::Mask mask;
        float lo, hi;
    };
    std::vector<Key> keys_;
    std::vector<std::uint32_t> keyOf_; // a pre-cluster: its entry in keys_
    std::vector<Formed> formed_;
    std::vector<std::uint32_t> open_;
    std::vector<double> formedSum_, formedLo_, formedHi_; // valueCount + 1 a formed cluster
};

} // namespace render
