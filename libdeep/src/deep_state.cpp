#include <deep/deep_state.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <numeric>
#include <vector>

namespace deep {
namespace {

bool lessDepth(float zfa, float zba, float zfb, float zbb) {
    return zfa < zfb || (zfa == zfb && zba < zbb);
}

} // namespace

StateReport measureState(const DeepImage& image, const RunOptions& options) {
    const int threads = options.threads;
    const float* zf = image.zFront();
    const float* zb = image.zBack();
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> scratch;
    struct Counts {
        std::size_t unsorted = 0, overlapping = 0;
    };
    auto body = [&](const tbb::blocked_range<std::size_t>& r, Counts c) {
        auto& order = scratch.local();
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            const SampleRange s = image.samples(p);
            if (s.count < 2) continue;
            bool sorted = true;
            for (std::size_t i = s.begin + 1; i < s.end() && sorted; ++i)
                if (lessDepth(zf[i], zb[i], zf[i - 1], zb[i - 1])) sorted = false;
            order.resize(s.count);
            std::iota(order.begin(), order.end(), std::uint32_t(0));
            if (!sorted) {
                ++c.unsorted;
                std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
                    return lessDepth(zf[s.begin + a], zb[s.begin + a], zf[s.begin + b],
                                     zb[s.begin + b]);
                });
            }
            // In depth order a pixel is non-overlapping when every sample begins at or after the
            // farthest back seen so far, and no two share both Z and ZBack.
            float farthest = zb[s.begin + order[0]];
            for (std::size_t k = 1; k < s.count; ++k) {
                const std::size_t i = s.begin + order[k], j = s.begin + order[k - 1];
                if (zf[i] < farthest || (zf[i] == zf[j] && zb[i] == zb[j])) {
                    ++c.overlapping;
                    break;
                }
                farthest = std::max(farthest, zb[i]);
            }
        }
        return c;
    };
    auto join = [](Counts a, const Counts& b) {
        a.unsorted += b.unsorted;
        a.overlapping += b.overlapping;
        return a;
    };
    Counts total;
    auto run = [&] {
        total = tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, image.pixelCount(), 1024),
                                     Counts{}, body, join);
    };
    if (threads > 0)
        tbb::task_arena(threads).execute(run);
    else
        run();

    StateReport report;
    report.unsortedPixels = total.unsorted;
    report.overlappingPixels = total.overlapping;
    report.state = strongestState(total.unsorted, total.overlapping);
    return report;
}

DeepState strongestState(std::size_t unsortedPixels, std::size_t overlappingPixels) {
    const bool sorted = unsortedPixels == 0, disjoint = overlappingPixels == 0;
    return sorted && disjoint ? DeepState::Tidy
           : disjoint         ? DeepState::NonOverlapping
           : sorted           ? DeepState::Sorted
                              : DeepState::Messy;
}

} // namespace deep
