#include "defocus_footprint.h"

#include <algorithm>
#include <cmath>

namespace deep::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::int64_t isqrt(std::int64_t x) {
    if (x <= 0) return 0;
    auto r = std::int64_t(std::sqrt(double(x)));
    while (r * r > x) --r;
    while ((r + 1) * (r + 1) <= x) ++r;
    return r;
}

} // namespace

ApertureShape::ApertureShape(const Aperture& aperture) {
    const int n = aperture.blades;
    if (n < 3) return;
    std::vector<std::array<double, 2>> v(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double t = kPi / 2 + aperture.rotationDegrees * (kPi / 180) + 2 * kPi * i / n;
        v[std::size_t(i)] = {std::cos(t), std::sin(t)};
    }
    for (int i = 0; i < n; ++i) {
        const auto& a = v[std::size_t(i)];
        const auto& b = v[std::size_t((i + 1) % n)];
        // Counter-clockwise: inside is on the left, ex (v - ay) - ey (u - ax) >= 0.
        const double ex = b[0] - a[0], ey = b[1] - a[1];
        planes_.push_back({ey, -ex, ey * a[0] - ex * a[1]});
    }
}

bool ApertureShape::uRange(double v, double& u0, double& u1) const {
    if (isDisk()) {
        if (v < -1.0 || v > 1.0) return false;
        u1 = std::sqrt(std::max(0.0, 1.0 - v * v));
        u0 = -u1;
        return true;
    }
    u0 = -1.0;
    u1 = 1.0;
    for (const auto& p : planes_) {
        const double rhs = p[2] - p[1] * v;
        if (p[0] > 1e-12)
            u1 = std::min(u1, rhs / p[0]);
        else if (p[0] < -1e-12)
            u0 = std::max(u0, rhs / p[0]);
        else if (rhs < -1e-12)
            return false;
    }
    if (u0 > u1 + 1e-12) return false;
    if (u0 > u1) u0 = u1 = 0.5 * (u0 + u1); // at a vertex
    return true;
}

Footprint::Footprint(const ApertureShape& shape, double scale) : shape_(&shape), scale_(scale) {
    if (shape.isDisk()) {
        radius2_ = std::int64_t(std::floor(scale * scale));
        reach_ = int(isqrt(radius2_));
    } else {
        reach_ = int(std::ceil(std::abs(scale)));
    }
}

Span Footprint::row(int dy) const {
    if (dy > reach_ || dy < -reach_) return {};
    if (shape_->isDisk()) {
        const int h = int(isqrt(radius2_ - std::int64_t(dy) * dy));
        return {-h, h};
    }
    if (scale_ == 0.0) return dy == 0 ? Span{0, 0} : Span{};
    double u0, u1;
    if (!shape_->uRange(-dy / scale_, u0, u1)) return dy == 0 ? Span{0, 0} : Span{};
    double a = scale_ * u0, b = scale_ * u1;
    if (a > b) std::swap(a, b);
    // A hair of slack so that offsets on an edge count as inside, like the disk's <=.
    Span s{int(std::ceil(a - 1e-9)), int(std::floor(b + 1e-9))};
    if (dy == 0) { // the centre is always inside
        s.lo = std::min(s.lo, 0);
        s.hi = std::max(s.hi, 0);
    }
    return s;
}

void Footprint::rows(int dy0, int n, Span* out) const {
    if (!shape_->isDisk()) {
        for (int i = 0; i < n; ++i) out[i] = row(dy0 + i);
        return;
    }
    for (int i = 0; i < n; ++i) {
        const std::int64_t dy = dy0 + i, rest = radius2_ - dy * dy;
        if (rest < 0) {
            out[i] = Span{};
            continue;
        }
        auto h = std::int64_t(std::sqrt(double(rest)));
        if (h * h > rest)
            --h;
        else if ((h + 1) * (h + 1) <= rest)
            ++h;
        out[i] = Span{int(-h), int(h)};
    }
}

std::uint64_t Footprint::count() const {
    std::uint64_t n = 0;
    for (int dy = -reach_; dy <= reach_; ++dy) {
        const Span s = row(dy);
        if (!s.empty()) n += std::uint64_t(s.hi - s.lo + 1);
    }
    return n;
}

Footprint::Cover Footprint::classify(int x0, int x1, int y0, int y1) const {
    if (shape_->isDisk()) {
        auto nearest = [](int a, int b) {
            return a > 0 ? std::int64_t(a) : b < 0 ? std::int64_t(-b) : 0;
        };
        auto farthest = [](int a, int b) {
            return std::int64_t(std::max(std::abs(a), std::abs(b)));
        };
        const std::int64_t nx = nearest(x0, x1), ny = nearest(y0, y1);
        if (nx * nx + ny * ny > radius2_) return Empty;
        const std::int64_t fx = farthest(x0, x1), fy = farthest(y0, y1);
        return fx * fx + fy * fy <= radius2_ ? Full : Partial;
    }
    bool full = true, any = false;
    for (int dy = y0; dy <= y1; ++dy) {
        const Span s = row(dy);
        if (s.empty() || s.hi < x0 || s.lo > x1) {
            full = false;
            continue;
        }
        any = true;
        if (s.lo > x0 || s.hi < x1) full = false;
    }
    return !any ? Empty : full ? Full : Partial;
}

} // namespace deep::detail
