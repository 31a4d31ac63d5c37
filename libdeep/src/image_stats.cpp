#include <deep/image_stats.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>

namespace deep {
namespace {

// The per-range part of ImageStats: integers only, so any split gives the same sums.
struct Partial {
    std::uint64_t samples = 0, pixelsWithSamples = 0;
    std::uint32_t maxSamples = 0;
    std::uint64_t hard = 0, matte = 0, additive = 0, partial = 0, unknown = 0;
    std::uint64_t point = 0, volume = 0, bad = 0;
    std::array<std::uint64_t, 65> coverage{};

    void add(const Partial& o) {
        samples += o.samples;
        pixelsWithSamples += o.pixelsWithSamples;
        maxSamples = std::max(maxSamples, o.maxSamples);
        hard += o.hard;
        matte += o.matte;
        additive += o.additive;
        partial += o.partial;
        unknown += o.unknown;
        point += o.point;
        volume += o.volume;
        bad += o.bad;
        for (std::size_t i = 0; i < coverage.size(); ++i) coverage[i] += o.coverage[i];
    }
};

} // namespace

ImageStats computeStats(const DeepImage& image, const RunOptions& options) {
    const int threads = options.threads;
    const float* zf = image.zFront();
    const float* zb = image.zBack();
    const Mask* masks = image.masks();
    const Flags* flags = image.flags();
    auto body = [&](const tbb::blocked_range<std::size_t>& r, Partial acc) {
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            const SampleRange s = image.samples(p);
            if (s.count == 0) continue;
            ++acc.pixelsWithSamples;
            acc.samples += s.count;
            acc.maxSamples = std::max(acc.maxSamples, s.count);
            for (std::size_t i = s.begin; i < s.end(); ++i) {
                const Flags f = flags[i];
                acc.hard += isHardSurface(f);
                acc.matte += isMatte(f);
                acc.additive += isAdditive(f);
                acc.partial += partialCount(f) != 0;
                acc.unknown += (f & ~kFlagsKnown) != 0;
                if (zb[i] == zf[i])
                    ++acc.point;
                else if (zb[i] > zf[i])
                    ++acc.volume;
                else
                    ++acc.bad; // NaN compares false both ways
                ++acc.coverage[std::size_t(bitCount(masks[i]))];
            }
        }
        return acc;
    };
    auto join = [](Partial a, const Partial& b) {
        a.add(b);
        return a;
    };
    Partial total;
    ImageStats stats;
    auto run = [&] {
        total = tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, image.pixelCount(), 4096),
                                     Partial{}, body, join);
        stats.measured = measureState(image, {threads, {}});
    };
    if (threads > 0)
        tbb::task_arena(threads).execute(run);
    else
        run();

    stats.pixels = image.pixelCount();
    stats.samples = total.samples;
    stats.pixelsWithSamples = total.pixelsWithSamples;
    stats.maxSamplesPerPixel = total.maxSamples;
    if (stats.pixels) stats.meanSamplesPerPixel = double(stats.samples) / double(stats.pixels);
    if (stats.pixelsWithSamples)
        stats.meanSamplesPerNonEmptyPixel = double(stats.samples) / double(stats.pixelsWithSamples);
    stats.hasMasks = image.hasMasks();
    stats.hardSurface = total.hard;
    stats.volumetric = total.samples - total.hard;
    stats.matte = total.matte;
    stats.additive = total.additive;
    stats.partialCount = total.partial;
    stats.unknownFlags = total.unknown;
    stats.pointSamples = total.point;
    stats.volumeSamples = total.volume;
    stats.badDepth = total.bad;
    stats.maskCoverage = total.coverage;
    stats.claimed = image.state();
    return stats;
}

} // namespace deep
