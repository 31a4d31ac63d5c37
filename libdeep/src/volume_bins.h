// The volume pre-pass of the sample limit K (docs/collapse.md, "Volume bins"), K >= 4: a pixel's
// thick log volumes (flags none or matte only), when another hit lies inside their runs or their
// fronts or backs spread over more than K groups within the depth tolerance (split further by
// alpha with an alpha key; so that the keys would not cluster them), are cut with the log law
// (sample_split.h) onto one set of depth bins: K / 4 - 1 quantiles of the pixel's optical depth
// and the fronts and backs of runs of touching or overlapping volumes. Every other hit inside a
// bin cuts that bin's pieces in its own subpixels only; a bin's cut depths form layers within the
// depth tolerance, and subpixels whose cuts fall in the same layers are cut alike: their pieces
// between two cuts keep one range, behind the one layer and in front of the next (so no hit of a
// covered subpixel lies inside a sample: the layering rule). In each subpixel the pieces of one
// bin and segment are composited front over back; where they overlap, on 8 sub-bins a bin as
// coincident volumes (hazards add, colour shared by optical depth), with other hits' depths as
// boundaries of every subpixel. The subpixels of a bin and segment cut alike with equal flags and
// id whose composites agree within the alpha (and colour) tolerance become one sample: union
// mask, the mean composite, the pieces' depth range within the segment. While that leaves more
// than K samples, groups of one bin, segment and key merge, the nearest in alpha first, ranked by
// their difference times the pixel's transmittance in front of the bin (no kernel). O(n log n +
// pieces x mask bits). What is left goes to the clustering and the K queue as before. Internal to
// the library.
#pragma once

#include "cluster.h"
#include "optical_quantiles.h"

#include <cstdint>
#include <vector>

namespace deep::detail {

class VolumeBinner {
public:
    /// Bins the candidates of `hits` (valid[i] says hit i may be clustered at all) into `out`:
    /// the other hits unchanged, in their order, then one hit per bin group. `source[j]` is the
    /// hit of `hits` whose id and UINT values out's hit j carries. Returns false (and leaves
    /// `out` undefined) when the pixel has too few candidates or binning would not reduce them.
    bool bin(const PixelHits& hits, const std::vector<std::uint8_t>& valid, const HitLayout& layout,
             const CollapseOptions& options, PixelHits& out, std::vector<std::uint32_t>& source,
             WorkMeter& meter);

private:
    enum class Outcome { Binned, GaveUp, Overlapped }; // Overlapped: pieces overlap where cut
    Outcome binAt(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                  const HitLayout& layout, const CollapseOptions& options, bool perSubpixel,
                  PixelHits& out, std::vector<std::uint32_t>& source, WorkMeter& meter);
    /// The candidates' fronts (and backs) in groups within the depth tolerance, each split by
    /// its first alphas' spread (with an alpha key), counted up to `most` + 1: when there are at
    /// most K of each, the depth and alpha keys cluster them well already.
    std::size_t depthGroups(const PixelHits& hits, const CollapseOptions& options, int most);
    /// perSubpixel: another hit inside a run cuts only the pieces of its own subpixels there
    /// (cuts_); otherwise its depths are boundaries of every subpixel.
    /// runs_: the candidates' runs of touching or overlapping ranges; whether another valid hit
    /// has a depth inside one.
    bool makeRuns(const PixelHits& hits, const std::vector<std::uint8_t>& valid);
    void boundaries(const PixelHits& hits, const std::vector<std::uint8_t>& valid, int bins,
                    bool perSubpixel, WorkMeter& meter);
    void subpixelCuts(const PixelHits& hits, const std::vector<std::uint8_t>& valid,
                      WorkMeter& meter);
    void prepare(std::size_t na, std::size_t nv);
    /// Cuts and composites the candidates [begin, end) onto the bins; true when pieces overlapped
    /// in a subpixel of a bin. Overlapping pieces are composited as coincident volumes only with
    /// `coincident` (otherwise the bins are left unfinished there: the caller starts again).
    bool accumulate(const PixelHits& hits, const HitLayout& layout, std::size_t begin,
                    std::size_t end, bool coincident, WorkMeter& meter);
    /// accumulate() with NA alphas and NV values known (-1: the layout's).
    template <int NA, int NV>
    bool accumulateAs(const PixelHits& hits, const HitLayout& layout, std::size_t begin,
                      std::size_t end, bool coincident, WorkMeter& meter);
    void refine(WorkMeter& meter);      // bins -> sub-bins (the bins kept in coarse_)
    void fold(const HitLayout& layout); // sub-bins composited back onto the bins
    void group(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
               WorkMeter& meter);
    void groupCut(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
                  std::uint32_t j, Mask cut, std::uint32_t& cls, WorkMeter& meter);
    /// items_ (subpixel, slot) of bin j grouped by alpha; each group's range clamped to
    /// [rangeLo, rangeHi].
    void groupItems(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
                    std::uint32_t cls, std::uint32_t j, double rangeLo, double rangeHi,
                    WorkMeter& meter);
    template <int NOUT> // NOUT alphas and values (-1: the layout's)
    void groupItemsAs(const HitLayout& layout, const CollapseOptions& options, std::uint32_t key,
                      std::uint32_t cls, std::uint32_t j, double rangeLo, double rangeHi,
                      WorkMeter& meter);
    // One piece of a candidate: its alphas and values, colour factors and optical depths.
    struct Piece {
        std::vector<double> part, factor, tau;
        void resize(std::size_t na, std::size_t nv);
    };
    void cutPiece(std::size_t k, double dx, const HitLayout& layout, const float* alpha,
                  const float* value, Piece& p) const;
    /// The piece dx of candidate k's depth range in a bin, pieces taken front to back (first:
    /// it begins at the candidate's front, last: it ends at its back): the whole candidate
    /// unchanged, else the log law with the last piece what its front pieces leave of the
    /// candidate's alpha (one expm1 fewer a cut candidate), colour factors without a division.
    template <int NA, int NV>
    void binPiece(std::size_t k, double dx, bool first, bool last, const HitLayout& layout,
                  const float* alpha, const float* value, double* frontPart, double* inverse,
                  Piece& p);
    // binPiece()'s state for any count of alphas: alpha of the front pieces, 1 / alpha
    std::vector<double> frontPart_, inverse_;
    /// Each value's colour per optical depth and additive colour (where its alpha is 0) of a
    /// piece, stored (first) or added.
    static void addHazards(const HitLayout& layout, const double* part, const double* tau,
                           double* hazard, double* additive, bool first);
    template <int NA, int NV>
    void addPiece(const HitLayout& layout, std::size_t j, int s, std::size_t slot, std::uint32_t k,
                  bool legacy, double u, double v, const Piece& p);
    // Accumulator slots: one a (bin, subpixel) cell and one more for each cut in it.
    std::size_t slots() const { return (bound_.size() - 1) * kSubpixelCount + cuts_.size(); }
    std::size_t slotOf(std::size_t cell) const {
        return cuts_.empty() ? cell : cell + cellCut_[cell];
    }
    void reduce(std::size_t limit, int nout, WorkMeter& meter);
    void write(const PixelHits& hits, int na, int nv, PixelHits& out,
               std::vector<std::uint32_t>& source) const;

    // A group of one bin: its subpixels' composites summed, to be stored as their mean.
    struct Group {
        // first: candidate position of its first hit; cls: the class of subpixels cut alike and
        // segment (0: the bin's uncut subpixels)
        std::uint32_t key, bin, count, first, cls;
        Mask mask;
        bool legacy; // every hit of it had no mask
        double zf, zb;
        std::size_t sum; // offset of its sums in groupSum_
        bool alive;
    };

    std::vector<std::uint32_t> cand_; // candidates, by (flags, id), then in the total order
    bool others_ = false;             // a valid hit is not a candidate
    bool frontOrder_ = false;         // makeRuns(): cand_ is in front order
    struct SortKey {
        std::uint64_t id, depth; // depth: Z's then ZBack's bits in a total order
        Flags flags;
        std::uint32_t hit;
    };
    std::vector<SortKey> keys_, sortScratch_;
    std::vector<std::uint64_t> frontKey_;             // bin(): a candidate's Z bits and position
    std::vector<std::uint64_t> keyScratch_;
    std::vector<std::uint32_t> buckets_;              // bucketSort()'s
    std::vector<int> checked_;           // groupItems(): the channels a tolerance checks
    std::vector<double> tolOf_;          // and their tolerances
    std::vector<double> firstOf_;        // groupItems(): per item, its first channel
    std::vector<const double*> entries_; // groupItems(): per item, its composite
    std::vector<std::uint32_t> bucketOf_, bucketStart_;
    std::vector<double> bound_;  // bin boundaries, ascending
    std::vector<double> coarse_; // the bins while bound_ holds sub-bins
    std::vector<double> foldAcc_;
    std::vector<Mask> foldCovered_, foldLegacy_;
    std::vector<std::uint32_t> foldFirst_;
    std::vector<std::pair<float, float>> depth_; // depth, first alpha
    std::vector<float> alphas_;
    // boundaries(): each candidate's density of optical depth, and the quantiles' finder
    std::vector<double> density_;
    OpticalQuantiles quantiles_;
    std::vector<std::uint8_t> binned_; // per hit: a candidate
    std::vector<std::pair<double, double>> runs_;
    std::vector<double> logT_; // per candidate and alpha: log1p(-alpha)
    std::vector<int> bits_;    // per candidate: its subpixels
    // Per bin and subpixel: lo, hi, the composite front over back (alphas, values), the optical
    // depth per alpha (kept only with coincident_), the colour weighted by optical depth and the
    // additive colour per value, and whether pieces overlapped there; covered_ per bin.
    std::vector<double> acc_;
    std::vector<Mask> covered_, legacy_;
    std::vector<std::uint32_t> first_; // per bin and subpixel: first hit there
    std::vector<int> order_;
    std::vector<double> lo_, hi_, sum_, tau_, hazard_, additive_;
    std::vector<Group> groups_;
    struct Cut {
        std::uint32_t cell; // bin * 64 + subpixel
        double z;
        Flags flags;
        std::uint64_t id;
    };
    std::vector<Cut> cuts_;              // by cell, then depth
    std::vector<std::uint32_t> cellCut_; // per cell: its first cut in cuts_ (one more at the end)
    std::vector<std::uint8_t> slotCovered_;
    std::vector<std::pair<int, std::size_t>> items_; // subpixel, slot
    std::vector<int> cutOrder_;
    std::vector<double> cutZ_, layerLo_, layerHi_; // a bin's cut depths and their layers
    std::vector<std::uint32_t> layers_;            // per cut subpixel: its cuts' layers
    std::uint32_t layerAt_[kSubpixelCount];
    Piece whole_, sub_;
    std::vector<double> groupSum_;
    void join(Group& a, Group& b, int nout);
    // reduce()'s candidate merges: two neighbouring groups, the least cost on top of the heap.
    struct MergePair {
        double cost;
        std::uint32_t x, y, cx, cy; // group indices and their counts when made
        bool operator<(const MergePair& o) const {
            return cost > o.cost || (cost == o.cost && (x > o.x || (x == o.x && y > o.y)));
        }
    };
    std::vector<MergePair> heap_;
    std::vector<std::uint32_t> next_, prev_;
    std::vector<double> pairCost_; // reduce()'s scan: the cost of (group, its next)
    std::size_t stride_ = 0;
    bool coincident_ = false; // accumulate()'s: the hazards of overlapping pieces are made
    bool weighted_ = false;   // accumulate()'s: every value has an alpha
};

} // namespace deep::detail
