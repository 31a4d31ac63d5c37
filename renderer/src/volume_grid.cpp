#include "volume_grid.h"

#include <algorithm>
#include <cmath>

namespace render {

void pixelDepthGrid(std::vector<float>& depths, const VolumeGridOptions& options,
                    std::vector<float>& out) {
    out.clear();
    std::sort(depths.begin(), depths.end());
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

} // namespace

void binSegments(const std::vector<VolumeSegment>& segments, const std::vector<float>& grid,
                 float firstOpaque, std::vector<VolumeSegment>& out) {
    out.clear();
    auto binOf = [&](const VolumeSegment& s) {
        const float mid = 0.5f * (s.tFront + s.tBack);
        return std::size_t(std::upper_bound(grid.begin(), grid.end(), mid) - grid.begin());
    };
    for (std::size_t i = 0; i < segments.size();) {
        const std::size_t bin = binOf(segments[i]);
        const bool event = bin % 2 == 1;
        const float lo = event ? grid[bin - 1] : 0.0f, hi = event ? grid[bin] : 0.0f;
        // In an event bin holding the first opaque hit only the fog in front of it is seen.
        const bool cutAtOpaque = event && firstOpaque > lo && firstOpaque < hi;
        std::size_t j = i;
        VolumeSegment sum;
        bool any = false;
        float densest = -1.0f;
        for (; j < segments.size() && binOf(segments[j]) == bin; ++j) {
            const VolumeSegment& s = segments[j];
            if (cutAtOpaque && 0.5f * (s.tFront + s.tBack) > firstOpaque) continue;
            if (!any)
                sum = s, any = true;
            else
                over(sum, s);
            if (minTau(s) > densest) densest = minTau(s), sum.medium = s.medium;
        }
        i = j;
        if (!any) continue;
        if (event) {
            if (cutAtOpaque) {
                // The alpha whose log-law share of [lo, firstOpaque] is the fog's own alpha there;
                // the colour scales with it (the log law splits colour in proportion to alpha).
                const double f = double(firstOpaque - lo) / double(hi - lo);
                const double a = sum.alpha;
                const double stretched = a >= 1.0 ? 1.0 : -std::expm1(std::log1p(-a) / f);
                sum.color *= a > 0 ? float(stretched / a) : 0.0f;
                sum.alpha = float(stretched);
                sum.opticalDepth /= float(f);
                sum.transmittance =
                    glm::vec3(std::exp(-sum.opticalDepth.x), std::exp(-sum.opticalDepth.y),
                              std::exp(-sum.opticalDepth.z));
            }
            sum.tFront = lo, sum.tBack = hi;
        }
        out.push_back(sum);
    }
}

} // namespace render
