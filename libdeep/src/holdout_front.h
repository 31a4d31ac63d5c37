// HoldoutMethod::AtFront and ::Averaged (holdout.h): src samples kept whole, each scaled per
// subpixel group by the holdout's transmittance at its front (or averaged over its depth range),
// and rebuilt in depth order so that, composited on their own, they add what they add with the
// holdout present. No cuts, no composite kernel.
#pragma once

#include <deep/deep_image.h>
#include <deep/holdout.h>
#include <deep/image_builder.h>
#include <deep/work_limits.h>

#include <cstdint>
#include <vector>

namespace deep::detail {

struct FrontScratch {
    std::vector<Mask> groups;      // subpixel groups of the pixel's samples of both images
    std::vector<double> hf, hb, a; // usable holdout samples: front, back, clamped alpha
    std::vector<double> logKeep;   // log(1 - alpha) of each
    std::vector<std::uint8_t> hard;
    std::vector<std::uint64_t> covers;    // per holdout sample: bit g set when it covers group g
    std::vector<std::size_t> order;       // usable src samples, by front then back
    std::vector<std::uint64_t> srcCovers; // per entry of `order`: the groups it covers
    std::vector<double> scale;            // per entry of order, group and alpha group: the factor
    std::vector<double> keepSrc, keepOut; // per alpha group: src's and the result's transmittance
    std::vector<std::uint32_t> distinct;  // per src sample: groups with distinct factors ...
    std::vector<Mask> distinctMask;       // ... and the subpixels of each
    std::vector<double> bz, tl, tr;       // one group's holdout boundaries, transmittance at each
    std::vector<double> slope;            // its rate of fall between boundaries m and m + 1
    std::vector<std::uint32_t> byFront, active; // table()'s sweep
    std::vector<std::uint8_t> activeSince;      // its straddling samples (all 0 between calls)
};

class FrontHoldout {
public:
    FrontHoldout(const DeepImage& src, const DeepImage& mask, const WorkLimits& limits,
                 HoldoutMethod method);
    /// Appends pixel (x, y) of the result to `out` and ends it there.
    void pixel(int x, int y, FrontScratch& s, SampleBlock& out) const;

private:
    void copy(std::size_t k, Mask mask, SampleBlock& out) const;
    void scaled(std::size_t k, Mask mask, const double* scale, SampleBlock& out) const;
    void split(int x, int y, const SampleRange& r, FrontScratch& s) const;
    double transmittance(const FrontScratch& s, std::uint64_t bit, double z, bool after) const;
    void table(FrontScratch& s, std::uint64_t bit) const;
    double lookup(const FrontScratch& s, double z, bool after) const;
    double averageTransmittance(const FrontScratch& s, double zf, double zb, double a, bool hard,
                                double t0) const;

    const DeepImage& src_;
    const DeepImage& mask_;
    WorkLimits limits_;
    int maskAlpha_ = -1;
    bool averaged_;            // HoldoutMethod::Averaged
    std::vector<int> alphas_;  // alpha channel of each alpha group (-1: emission only)
    std::vector<int> groupOf_; // per src channel: its alpha group (-1 for UINT)
    std::vector<std::uint8_t> isAlpha_;
};

} // namespace deep::detail
