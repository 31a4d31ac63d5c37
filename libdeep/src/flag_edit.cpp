#include <deep/flag_edit.h>

#include "op_support.h"

#include <atomic>

namespace deep {

std::size_t setFlagBits(DeepImage& image, Flags bits, bool on, const FlagEditOptions& options) {
    const int threads = options.threads;
    const SampleSelector selected(image, options.selection);
    Flags* flags = image.flags();
    std::atomic<std::size_t> total{0};
    detail::parallelFor(image.sampleCount(), threads, 1 << 14,
                        [&](const tbb::blocked_range<std::size_t>& r) {
                            std::size_t n = 0;
                            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                                if (!selected(i)) continue;
                                ++n;
                                flags[i] = on ? flags[i] | bits : flags[i] & ~bits;
                            }
                            total += n;
                        });
    if (on && bits != 0 && total > 0) image.setHasMasks(true);
    return total;
}

} // namespace deep
