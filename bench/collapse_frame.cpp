// bench_collapse_frame: a generated frame of fog-like overlapping volumes, read and collapsed with
// the recommended preset, both timed (docs/collapse.md; bench/run_collapse_search.sh runs it).
//   bench_collapse_frame --write OUT.exr [--size WIDTHxHEIGHT] [--samples N]
//   bench_collapse_frame --read IN.exr [--search greedy|queue|both] [--without-bins yes]
//                        [--threads T] [--reps N]
//   bench_collapse_frame --read-rows IN.exr [--collapse-rows yes] [--threads T]
// --write: every subpixel ray crosses the fog in 3 or 4 consecutive segments (N a pixel on
// average, default 240; one-bit masks, depths jittered per ray so rays overlap in depth, density
// smooth over tens of pixels), HALF RGBA, ZIPS, written in blocks of rows (DeepRowWriter). --read:
// the wall and CPU time of readDeepImage and of collapse(CollapseOptions::recommended()) per search
// (the queue also without the volume bins with --without-bins yes; the greedy always with them),
// the samples before and after, the merges made by the limit and the flattened error (max, mean,
// p99); with --reps N each collapse runs N times more and the least and the median CPU seconds
// of a run are printed too (for a frame small enough to repeat: the 128x72 one). --read-rows: the
// time of reading the file in blocks of rows (DeepRowReader, about 2^22 samples a block) and
// nothing else; with --collapse-rows yes each block is also collapsed with
// the recommended preset (queue, bins), the reads and the collapses timed apart, side by side.
#include <deep/collapse.h>
#include <deep/deep_stream.h>
#include <deep/exr_io.h>
#include <deep/flatten_difference.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

double cpuSeconds() {
    return double(std::clock()) / CLOCKS_PER_SEC;
}

struct Timer {
    std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
    std::clock_t cpu = std::clock();
    void print(const char* what) const {
        std::printf("%s: %.2f s wall, %.2f s CPU\n", what,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count(),
                    double(std::clock() - cpu) / CLOCKS_PER_SEC);
    }
};

std::uint64_t mix(std::uint64_t z) { // splitmix64's finaliser
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

double uniform(std::uint64_t& s) {
    return double(mix(s += 0x9E3779B97F4A7C15ULL) >> 11) * 0x1.0p-53;
}

// Rows [y0, y1] of the frame (a pixel's samples depend on its x and y alone, so blocks of rows
// make the same frame as one image).
deep::DeepImage fogRows(int width, int height, int y0, int y1, int perPixel) {
    std::vector<deep::Channel> channels;
    for (const char* n : {"R", "G", "B", "A"})
        channels.push_back({n, deep::ChannelType::Half, deep::ChannelRole::Color, -1});
    deep::DeepImage image(deep::Box2i({0, y0}, {width - 1, y1}),
                          deep::Box2i({0, 0}, {width - 1, height - 1}), channels);
    const double fourFraction = perPixel / 64.0 - 3.0; // rays with 4 segments, the rest 3
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (int y = y0; y <= y1; ++y)
        for (int x = 0; x < width; ++x) {
            std::uint64_t s = std::uint64_t(y) * 1000003u + std::uint64_t(x);
            std::uint32_t n = 0;
            for (int r = 0; r < 64; ++r) n += uniform(s) < fourFraction ? 4 : 3;
            counts[image.pixelIndex(x, y)] = n;
        }
    image.setSampleCounts(counts);
    std::size_t i = 0;
    for (int y = y0; y <= y1; ++y)
        for (int x = 0; x < width; ++x) {
            std::uint64_t s = std::uint64_t(y) * 1000003u + std::uint64_t(x);
            std::uint64_t jitter = s ^ 0x5DEECE66DULL;
            for (int r = 0; r < 64; ++r) {
                const int segments = uniform(s) < fourFraction ? 4 : 3;
                const double u = x + (r % 8 + 0.5) / 8.0, v = y + (r / 8 + 0.5) / 8.0;
                const double density = 0.25 + 0.15 * std::sin(u / 37.0) * std::cos(v / 23.0);
                double z = 1.0 + 0.3 * uniform(jitter);
                for (int k = 0; k < segments; ++k, ++i) {
                    const double length = 0.4 + 0.3 * uniform(jitter);
                    const double a = 1.0 - std::exp(-density * length);
                    const double tint = 0.9 + 0.1 * std::sin(z * 3.0 + u / 50.0);
                    image.zFront()[i] = float(z);
                    image.zBack()[i] = float(z + length);
                    image.masks()[i] = deep::Mask(1) << r;
                    image.flags()[i] = deep::kFlagsNone;
                    image.channelData(0)[i] = float(a * 0.70 * tint);
                    image.channelData(1)[i] = float(a * 0.75 * tint);
                    image.channelData(2)[i] = float(a * 0.80);
                    image.channelData(3)[i] = float(a);
                    z += length;
                }
            }
        }
    image.setHasZBack(true);
    image.setHasMasks(true);
    return image;
}

} // namespace

int main(int argc, char** argv) {
    std::string write, read, readRows, search = "both";
    int width = 960, height = 540, perPixel = 240, threads = 0, reps = 1;
    bool withoutBins = false, collapseRows = false;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--write")
            write = v;
        else if (a == "--read")
            read = v;
        else if (a == "--read-rows")
            readRows = v;
        else if (a == "--size")
            std::sscanf(v.c_str(), "%dx%d", &width, &height);
        else if (a == "--samples")
            perPixel = std::atoi(v.c_str());
        else if (a == "--search")
            search = v;
        else if (a == "--without-bins")
            withoutBins = v == "yes";
        else if (a == "--collapse-rows")
            collapseRows = v == "yes";
        else if (a == "--threads")
            threads = std::atoi(v.c_str());
        else if (a == "--reps")
            reps = std::max(1, std::atoi(v.c_str()));
        else {
            std::fprintf(stderr, "bench_collapse_frame: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    try {
        if (!write.empty()) {
            if (perPixel < 192 || perPixel > 256) {
                std::fprintf(stderr, "bench_collapse_frame: --samples takes 192 to 256\n");
                return 2;
            }
            // Streamed in blocks of rows of about 2^22 samples (the whole 1920x1080 frame is
            // 500 M samples, 17 GB in memory).
            deep::WriteOptions wo;
            wo.threads = threads;
            const deep::Box2i frame({0, 0}, {width - 1, height - 1});
            deep::DeepRowWriter writer(write, frame, frame, wo);
            const int rows = std::max(1, (1 << 22) / std::max(1, width * perPixel));
            std::size_t samples = 0;
            for (int y = 0; y < height; y += rows) {
                const deep::DeepImage block =
                    fogRows(width, height, y, std::min(height, y + rows) - 1, perPixel);
                writer.writeRows(block);
                samples += block.sampleCount();
            }
            writer.finish();
            std::printf("wrote %s: %dx%d, %zu samples (%.1f a pixel)\n", write.c_str(), width,
                        height, samples, double(samples) / (double(width) * height));
        }
        if (!readRows.empty()) {
            // A streamed read only, as exrdeepcollapse reads (blocks of rows, one decoded at a
            // time): what the whole frame's collapse is measured against.
            deep::ReadOptions ro;
            ro.threads = threads;
            const Timer t;
            deep::DeepRowReader reader(readRows, ro);
            const deep::Box2i& w = reader.dataWindow();
            const int height = w.max.y - w.min.y + 1;
            const double perRow = double(reader.sampleCount()) / std::max(1, height);
            const int rows = std::max(reader.chunkRows(), int((1 << 22) / std::max(1.0, perRow)));
            deep::DeepImage block = reader.shape();
            std::uint64_t samples = 0, collapsed = 0, merges = 0;
            double readCpu = 0.0, collapseCpu = 0.0;
            deep::CollapseOptions o = deep::CollapseOptions::recommended();
            o.threads = threads;
            for (int y = w.min.y; y <= w.max.y; y += rows) {
                const double c0 = cpuSeconds();
                reader.readRows(y, std::min(w.max.y, y + rows - 1), block);
                samples += block.sampleCount();
                const double c1 = cpuSeconds();
                readCpu += c1 - c0;
                if (!collapseRows) continue;
                deep::CollapseStats stats;
                collapsed += deep::collapse(block, o, &stats).sampleCount();
                merges += stats.limitMerges;
                collapseCpu += cpuSeconds() - c1;
            }
            t.print(("read in blocks of " + std::to_string(rows) + " rows" +
                     (collapseRows ? ", each collapsed" : ""))
                        .c_str());
            std::printf("  %llu samples\n", (unsigned long long)samples);
            if (collapseRows)
                std::printf("  reading %.2f s CPU, collapsing %.2f s CPU (%.2fx the reading): "
                            "%llu samples, %llu merges by the limit\n",
                            readCpu, collapseCpu, collapseCpu / std::max(readCpu, 1e-9),
                            (unsigned long long)collapsed, (unsigned long long)merges);
        }
        if (read.empty()) return 0;
        deep::ReadOptions ro;
        ro.threads = threads;
        const Timer readTime;
        const deep::DeepImage in = deep::readDeepImage(read, ro);
        readTime.print("read");
        for (const std::string name : {"queue", "queue, no volume bins", "greedy"}) {
            const bool queue = name != "greedy", bins = name == "queue";
            if (search != "both" && search != name.substr(0, name.find(','))) continue;
            if (queue && !bins && !withoutBins) continue;
            deep::CollapseOptions o = deep::CollapseOptions::recommended();
            o.search = queue ? deep::CollapseSearch::Queue : deep::CollapseSearch::Greedy;
            o.volumeBins = bins || !queue;
            o.threads = threads;
            deep::CollapseStats stats;
            const Timer t;
            deep::DeepImage out = deep::collapse(in, o, &stats);
            t.print(("collapse --preset recommended, " + name).c_str());
            if (reps > 1) {
                std::vector<double> cpu;
                for (int r = 0; r < reps; ++r) {
                    const double c0 = cpuSeconds();
                    out = deep::collapse(in, o, &stats);
                    cpu.push_back(cpuSeconds() - c0);
                }
                std::sort(cpu.begin(), cpu.end());
                std::printf("  %d more runs: least %.4f s CPU, median %.4f s\n", reps, cpu.front(),
                            cpu[cpu.size() / 2]);
            }
            const deep::FlattenDifference d = deep::flattenDifference(in, out, {{}, threads});
            std::printf("  samples %zu -> %zu, %llu merges by the limit, flattened error max "
                        "%.3g mean %.3g p99 %.3g\n",
                        in.sampleCount(), out.sampleCount(), (unsigned long long)stats.limitMerges,
                        d.max, d.mean, d.p99);
            std::fflush(stdout);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_collapse_frame: %s\n", e.what());
        return 1;
    }
    return 0;
}
