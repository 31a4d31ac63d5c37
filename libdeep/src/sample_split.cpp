#include <deep/sample_split.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace deep {

double depthFraction(double zf, double zb, double z) {
    if (!(zb > zf)) return z >= zf ? 1.0 : 0.0;
    return std::clamp((z - zf) / (zb - zf), 0.0, 1.0);
}

SplitAlpha splitFraction(double alpha, bool hardSurface, double xu, double xv) {
    const double dx = xv - xu;
    if (!(dx > 0.0)) return {};
    const double a = std::clamp(alpha, 0.0, 1.0);
    if (hardSurface) {
        // Un-under extraction of the linear ramp A(x) = a x.
        const double transmitted = 1.0 - a * xu;
        return {a * dx / transmitted, dx / transmitted};
    }
    if (a >= 1.0) return {1.0, 1.0};
    if (a < double(FLT_MIN)) return {a * dx, dx};
    const double part = -std::expm1(dx * std::log1p(-a));
    return {part, part / a};
}

SplitAlpha splitSample(double alpha, bool hardSurface, double zf, double zb, double u, double v) {
    if (!(v > u)) return {};
    return splitFraction(alpha, hardSurface, depthFraction(zf, zb, u), depthFraction(zf, zb, v));
}

} // namespace deep
