#include "log_transmittance.h"

#include "sample_unpack.h"

#include <vector>

namespace deep::detail {

const double* halfLogTransmittances() {
    static const std::vector<double> table = [] {
        std::vector<double> t(0x3C01);
        for (std::uint32_t h = 0; h <= 0x3C00u; ++h) {
            const std::uint32_t bits = halfBitsToFloatBits(h);
            float f;
            std::memcpy(&f, &bits, sizeof f);
            t[h] = f < 1.0f ? std::log1p(-double(f)) : -HUGE_VAL;
        }
        return t;
    }();
    return table.data();
}

} // namespace deep::detail
