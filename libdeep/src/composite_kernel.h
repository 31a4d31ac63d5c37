// The exact per-subpixel compositing kernel behind flatten(): samples in one subpixel, any overlap.
// Internal to the library (not installed); tested directly in composite_kernel_test.cpp.
#pragma once

#include "composite_far_ramps.h"

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace deep::detail {

/// Sample kinds for the kernel.
enum : std::uint8_t { kKindHard = 1, kKindMatte = 2 };

/// Samples of one alpha group, already sanitised, sorted by (zf, zb). `color` holds `colorCount`
/// premultiplied values per sample, sample-major. Log samples of alpha 1 must have been turned into
/// point samples at their front depth (exactly equivalent, and keeps the hazard finite).
struct SampleSet {
    const double* zf = nullptr;
    const double* zb = nullptr;
    const double* alpha = nullptr;
    const double* color = nullptr;
    const std::uint8_t* kind = nullptr;
    int colorCount = 0;
};

struct CompositeResult {
    double alpha = 0.0;
    double zNearest = 0.0; ///< front depth of the nearest visible sample adding alpha, +inf if none
    // colour values are written to the caller's array
};

/// Scratch buffers reused across calls, so the kernel allocates nothing per pixel.
struct KernelScratch {
    std::vector<double> depths, beta, hardIntegrals, pieceAlpha, pieceColor;
    std::vector<std::uint8_t> pieceKind;
    std::vector<std::uint32_t> piecePosition, activePosition;
    std::vector<std::uint32_t> active;
    std::vector<double> opticalDepths;
    // The sweep's: thick samples by back depth, the active log and hard samples with each one's
    // slot, per-position rates, and the running integral at each log sample's front.
    std::vector<std::uint32_t> ends, activeLog, activeHard, slot;
    std::vector<std::pair<double, std::uint32_t>> endKeys;
    std::vector<double> rate, emission, frontIntegral, hardEmission;
    // The sweep's far hard surfaces (composite_far_ramps.h): the near ones listed with their
    // slots, which ones are far, and the roots' distances when the sums are built.
    FarRamps far;
    std::vector<std::uint32_t> activeNear, nearSlot;
    std::vector<std::uint8_t> isFar;
    std::vector<double> rootDistance, distanceOrder;
    /// Work budget (WorkLimits::maxStepsPerPixel): composite() adds its steps to `steps` and
    /// throws StepLimitExceeded once they pass `stepLimit` (0 = no limit). Callers reset `steps`
    /// at each pixel.
    std::uint64_t steps = 0;
    std::uint64_t stepLimit = 0;
};

/// Thrown by composite() when KernelScratch::stepLimit is passed; the caller names the pixel.
struct StepLimitExceeded {
    std::uint64_t limit;
};

/// What each sample added to the result, for callers that rebuild samples (holdout).
struct SampleContributions {
    double* alpha = nullptr; ///< per position k of the index list (0 for mattes)
    double* color = nullptr; ///< colorCount values per position k
};

/// Composites the samples `index[0..count)` (ascending (zf, zb)) of `set` front to back with the
/// exact model: analytic per depth interval when `steps` is 0, else `steps` slices per interval.
/// Writes colorCount values to `colorOut`; with `contributions`, also each sample's share of them
/// (they sum to the result). Analytic groups of more than kSweepMinSamples overlapping samples go
/// to compositeSweep(), the others (and numeric mode) to compositeDirect().
CompositeResult composite(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          int steps, double* colorOut, KernelScratch& scratch,
                          const SampleContributions* contributions = nullptr);

/// Groups of at most this many samples keep the direct path; the sweep is faster from about 8
/// samples up and rounds differently (1e-12 against the direct path). Until df5caa8 it was 24, to
/// keep the bits of every output made before the sweep.
constexpr std::size_t kSweepMinSamples = 8;

/// composite() visiting every active sample in every interval: O(active) an interval, O(n^2) for
/// n samples that all overlap. Also the numeric mode.
CompositeResult compositeDirect(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                                int steps, double* colorOut, KernelScratch& scratch,
                                const SampleContributions* contributions = nullptr);

/// compositeDirect() in analytic mode without contributions, for a count of at least 1 and
/// samples that are not disjoint: the same bits with less bookkeeping
/// (composite_direct_analytic.cpp).
CompositeResult compositeDirectAnalytic(const SampleSet& set, const std::uint32_t* index,
                                        std::size_t count, double* colorOut,
                                        KernelScratch& scratch);

/// The state of compositeDirectAnalytic() stopped before an interval: what the subpixel groups
/// of a pixel share in front of the first sample that some of them lack.
struct DirectPrefix {
    bool valid = false;
    std::size_t depth = 0; ///< index of the last depth whose events are done
    double z = 0.0;        ///< that depth
    std::size_t next = 0;  ///< samples of the index list started
    double T = 1.0, alpha = 0.0, zNearest = 0.0;
    std::uint64_t steps = 0; ///< work done, counted again by each group that resumes
    std::vector<double> color, opticalDepths, lengths;
    std::vector<std::uint32_t> active;
    std::vector<std::uint32_t> index; ///< the started samples, in index order
};

/// Runs compositeDirectAnalytic() on `index` (at least 1 sample) through the events of the last
/// depth below `zStop`; `prefix.valid` is false when no depth is below it. The index lists of
/// every group that resumes from it must agree with `index` on every sample with a front or back
/// below `zStop`.
void directAnalyticPrefix(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          double zStop, KernelScratch& scratch, DirectPrefix& prefix);

/// compositeDirectAnalytic() of a group from `prefix` on: the bits of a run from the start.
/// False (nothing written) unless the group's index list starts with the prefix's started
/// samples and starts no other sample at or in front of the prefix's last depth.
bool directAnalyticResume(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                          const DirectPrefix& prefix, double* colorOut, KernelScratch& scratch,
                          CompositeResult& result);

/// composite() in analytic mode as a sweep over the depth boundaries (composite_sweep.cpp): the
/// log samples' rates are running sums, so an interval costs O(1 + m^2) with m hard surfaces
/// active in it (O(m (m + S)) above 12), and n log samples O(n log n). Agrees with
/// compositeDirect() to rounding.
CompositeResult compositeSweep(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                               double* colorOut, KernelScratch& scratch,
                               const SampleContributions* contributions = nullptr);

/// Every front and back of set[index[0..count)], sorted, duplicates removed, into `depths`.
void sortedDepths(const SampleSet& set, const std::uint32_t* index, std::size_t count,
                  std::vector<double>& depths);

/// True when no two of the samples 0..count-1 of `set` (ascending (zf, zb)) overlap or coincide.
/// Then no subset of them does either, and each composites whole with plain "over".
bool isDisjoint(const SampleSet& set, std::size_t count);

/// composite() of the samples among 0..count-1 whose mask shares a bit with `group`, for a set
/// where isDisjoint() holds: the arithmetic of composite()'s disjoint path without an index list.
CompositeResult compositeDisjoint(const SampleSet& set, const std::uint64_t* masks,
                                  std::uint64_t group, std::size_t count, double* colorOut);

/// I_k = integral over [0,1] of t^k exp(-s t) dt for k = 0..n, s >= 0, into out[0..n].
void expMoments(double s, int n, double* out);

} // namespace deep::detail
