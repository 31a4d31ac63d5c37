#include "volume_grid.h"

#include "deep/radix_sort.h"

#include <algorithm>
#include <cmath>

namespace render {

namespace {

// Sorts the depths ascending, `scratch` holding a copy: from a few hundred (64 rays' depths), by
// libdeep's radix sort of their ordered bits, which gives std::sort's array for numbers that are
// not zeros of both signs.
void sortDepths(std::vector<float>& depths, std::vector<float>& scratch) {
    if (depths.size() < 64) {
        std::sort(depths.begin(), depths.end());
        return;
    }
    deep::detail::radixSort(depths, scratch, deep::detail::orderedBits);
}

} // namespace

void pixelDepthGrid(std::vector<float>& depths, const VolumeGridOptions& options,
                    std::vector<float>& out) {
    sortDepths(depths, out); // `out` as the scratch: it is filled after
    out.clear();
    for (std::size_t i = 0; i < depths.size();) {
        const float lo = depths[i];
        float hi = lo;
        std::size_t j = i + 1;
        while (j < depths.size() && depths[j] - hi <= options.tolerance * std::abs(hi))
            hi = depths[j++];
        float a = lo - options.pad * std::abs(lo), b = hi + options.pad * std::abs(hi);
        // Strictly around the chain, and never before the previous bin's end (the chains are
        // further apart than the two pads unless pad > tolerance / 2).
        a = std::min(std::nextafter(lo, -HUGE_VALF), a);
        b = std::max(std::nextafter(hi, HUGE_VALF), b);
        if (!out.empty()) a = std::max(a, out.back());
        out.push_back(a);
        out.push_back(b);
        i = j;
    }
}

namespace {

// `front` over `back` (consecutive along the ray), as the flat render composites them.
void over(VolumeSegment& front, const VolumeSegment& back) {
    front.color += (1.0f - front.alpha) * back.color;
    front.alpha = 1.0f - (1.0f - front.alpha) * (1.0f - back.alpha);
    front.opticalDepth += back.opticalDepth;
    front.transmittance *= back.transmittance;
    front.tFront = std::min(front.tFront, back.tFront);
    front.tBack = std::max(front.tBack, back.tBack);
    front.behind = back.behind;
}

float minTau(const VolumeSegment& s) {
    return std::min({s.opticalDepth.x, s.opticalDepth.y, s.opticalDepth.z});
}

// exp(-tau) per channel; grey media (equal channels) take one exp.
glm::vec3 transmittanceOf(const glm::vec3& tau) {
    const float x = std::exp(-tau.x);
    return glm::vec3(x, tau.y == tau.x ? x : std::exp(-tau.y),
                     tau.z == tau.x ? x : std::exp(-tau.z));
}

// The parts of one segment `s` by the log law (deep-semantics section 2): the part between depths
// u < v has alpha 1 - (1 - a)^(fraction of the depth), colour in proportion to alpha (for alpha
// 0, to depth). The parts composited front to back give the segment back. log1p(-a) is the
// segment's, computed once for all its parts.
class LogLawParts {
public:
    explicit LogLawParts(const VolumeSegment& s) : s_(s) {}
    VolumeSegment operator()(float u, float v) {
        const double fraction = double(v - u) / double(s_.tBack - s_.tFront);
        VolumeSegment p = s_;
        p.tFront = u, p.tBack = v;
        p.opticalDepth = s_.opticalDepth * float(fraction);
        p.transmittance = transmittanceOf(p.opticalDepth);
        const double a = s_.alpha;
        if (a >= 1.0) { // all of it at the front
            const bool first = u == s_.tFront;
            p.alpha = first ? 1.0f : 0.0f;
            p.color = first ? s_.color : glm::vec3(0);
        } else if (a > 0.0) {
            if (!haveLog_) logKeep_ = std::log1p(-a), haveLog_ = true;
            p.alpha = float(-std::expm1(fraction * logKeep_));
            p.color = s_.color * float(double(p.alpha) / a);
        } else {
            p.color = s_.color * float(fraction);
        }
        return p;
    }

private:
    const VolumeSegment& s_;
    double logKeep_ = 0.0;
    bool haveLog_ = false;
};

} // namespace

void binSegments(const std::vector<VolumeSegment>& segments, const std::vector<float>& grid,
                 float firstOpaque, std::vector<VolumeSegment>& out) {
    out.clear();
    std::size_t bin = 0;
    VolumeSegment sum;
    bool any = false;
    float densest = -1.0f;
    auto finish = [&] {
        if (!any) return;
        any = false;
        if (bin % 2 == 1) { // an event bin: stretched over all of it
            const float lo = grid[bin - 1], hi = grid[bin];
            if (firstOpaque > lo && firstOpaque < hi) {
                // The alpha whose log-law share of [lo, firstOpaque] is the fog's own alpha
                // there; the colour scales with it.
                const double f = double(firstOpaque - lo) / double(hi - lo);
                const double a = sum.alpha;
                const double stretched = a >= 1.0 ? 1.0 : -std::expm1(std::log1p(-a) / f);
                sum.color *= a > 0 ? float(stretched / a) : 0.0f;
                sum.alpha = float(stretched);
                sum.opticalDepth /= float(f);
                sum.transmittance = transmittanceOf(sum.opticalDepth);
            }
            sum.tFront = lo, sum.tBack = hi;
        }
        out.push_back(sum);
    };
    // In an event bin holding the first opaque hit only the fog in front of it is seen (the
    // ray's own cut there, so no part straddles it).
    auto hidden = [&](std::size_t b, float u, float v) {
        return b % 2 == 1 && firstOpaque > grid[b - 1] && firstOpaque < grid[b] &&
               0.5f * (u + v) > firstOpaque;
    };
    auto add = [&](std::size_t b, const VolumeSegment& p) {
        if (!any) {
            sum = p, any = true, bin = b, densest = minTau(p);
        } else {
            over(sum, p);
            if (minTau(p) > densest) densest = minTau(p), sum.medium = p.medium;
        }
    };
    for (const VolumeSegment& s : segments) {
        if (!(s.tBack > s.tFront)) continue;
        // Bin b holds [grid[b - 1], grid[b]] (bin 0 everything before grid[0]).
        std::size_t b =
            std::size_t(std::upper_bound(grid.begin(), grid.end(), s.tFront) - grid.begin());
        LogLawParts part(s);
        for (float u = s.tFront; u < s.tBack; ++b) {
            const float v = b < grid.size() ? std::min(s.tBack, grid[b]) : s.tBack;
            if (any && b != bin) finish();
            if (!hidden(b, u, v)) add(b, u == s.tFront && v == s.tBack ? s : part(u, v));
            u = v;
        }
    }
    finish();
}

} // namespace render
