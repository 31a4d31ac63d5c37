#include "pixel_shares.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace deep::detail {

void PixelShares::prepare(const DeepImage& image, const SampleRange& r) {
    count_ = r.count;
    order_.clear();
    const float* zf = image.zFront();
    const float* zb = image.zBack();
    for (std::uint32_t i = 0; i < r.count; ++i) {
        const std::size_t k = r.begin + i;
        if (std::isnan(zf[k]) || std::isnan(zb[k]) || zf[k] == -INFINITY) continue;
        order_.push_back(i);
    }
    auto front = [&](std::uint32_t i) { return std::min(zf[r.begin + i], zb[r.begin + i]); };
    auto back = [&](std::uint32_t i) { return std::max(zf[r.begin + i], zb[r.begin + i]); };
    std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
        return front(a) < front(b) || (front(a) == front(b) && back(a) < back(b));
    });
    const std::size_t n = order_.size();
    zf_.resize(n);
    zb_.resize(n);
    weight_.resize(n);
    kind_.resize(n);
    mask_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
        const std::size_t k = r.begin + order_[j];
        zf_[j] = front(order_[j]);
        zb_[j] = back(order_[j]);
        if (std::isinf(zb_[j]) && !std::isinf(zf_[j])) zb_[j] = zf_[j]; // as flatten: a point
        const Flags f = image.flags()[k];
        kind_[j] = std::uint8_t((isHardSurface(f) ? kKindHard : 0) | (isMatte(f) ? kKindMatte : 0));
        weight_[j] = isAdditive(f) && partialCount(f) > 0 ? partialCount(f) / 256.0 : 1.0;
        mask_[j] = effectiveMask(image.masks()[k]);
    }
    groups_.assign(1, kMaskFull);
    for (std::size_t j = 0; j < n; ++j) {
        if (mask_[j] == kMaskFull) continue;
        const std::size_t ng = groups_.size();
        for (std::size_t g = 0; g < ng; ++g) {
            const Mask in = groups_[g] & mask_[j], out = groups_[g] & ~mask_[j];
            if (in && out) {
                groups_[g] = in;
                groups_.push_back(out);
            }
        }
    }
}

double PixelShares::compute(const double* alpha, std::vector<double>& alphaShare,
                            std::vector<double>& transfer) {
    alphaShare.assign(count_, 0.0);
    transfer.assign(count_, 0.0);
    const std::size_t n = order_.size();
    kzb_.resize(n);
    ka_.resize(n);
    kc_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
        double a = alpha[order_[j]];
        a = std::isfinite(a) ? std::min(1.0, std::max(0.0, a)) : 0.0;
        ka_[j] = std::min(1.0, a * weight_[j]);
        kc_[j] = (kind_[j] & kKindMatte) ? 0.0 : weight_[j]; // unit colour, weighted like flatten
        // A log sample of alpha 1 is opaque just behind its front: a point there (exact).
        kzb_[j] = !(kind_[j] & kKindHard) && ka_[j] >= 1.0 ? zf_[j] : zb_[j];
    }
    const SampleSet set{zf_.data(), kzb_.data(), ka_.data(), kc_.data(), kind_.data(), 1};
    double total = 0.0;
    for (const Mask g : groups_) {
        index_.clear();
        for (std::size_t j = 0; j < n; ++j)
            if (mask_[j] & g) index_.push_back(std::uint32_t(j));
        if (index_.empty()) continue;
        // Depth order again: turning opaque volumes into points can move their backs.
        std::stable_sort(index_.begin(), index_.end(), [&](std::uint32_t a, std::uint32_t b) {
            return zf_[a] < zf_[b] || (zf_[a] == zf_[b] && kzb_[a] < kzb_[b]);
        });
        ca_.resize(index_.size());
        cc_.resize(index_.size());
        out_.resize(1);
        const SampleContributions contrib{ca_.data(), cc_.data()};
        const CompositeResult res =
            composite(set, index_.data(), index_.size(), 0, out_.data(), kernel_, &contrib);
        const double w = bitCount(g) / 64.0;
        total += w * res.alpha;
        for (std::size_t k = 0; k < index_.size(); ++k) {
            const std::uint32_t i = order_[index_[k]];
            alphaShare[i] += w * ca_[k];
            transfer[i] += w * cc_[k];
        }
    }
    return total;
}

} // namespace deep::detail
