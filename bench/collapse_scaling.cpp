// bench_collapse_scaling: the cost of the sample limit K in one pixel as its samples grow. One
// pixel of n samples: overlapping masked volumes (random masks, fronts spread over [0, 1), each
// 10 deep, so all overlap) or full-mask points at random depths; collapse() to K (default 4),
// exact keys otherwise, one thread, limits off. Per n: the best of --reps times, the merges and the
// measured cost; then the log-log slope of time against n over the rows. Stops growing n once a
// run took longer than --max-seconds.
//   bench_collapse_scaling [--kind volumes|points] [--k K] [--max-n N] [--max-seconds S]
//                          [--reps R]
#include <deep/collapse.h>
#include <deep/flags.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

deep::DeepImage onePixel(int n, bool volumes) {
    deep::DeepImage image(deep::Box2i({0, 0}, {0, 0}), {{"R", deep::ChannelType::Float},
                                                        {"G", deep::ChannelType::Float},
                                                        {"B", deep::ChannelType::Float},
                                                        {"A", deep::ChannelType::Float}});
    image.setSampleCounts({std::uint32_t(n)});
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < n; ++i) {
        const float z = u(rng), a = 0.02f + 0.1f * u(rng);
        image.zFront()[i] = z;
        image.zBack()[i] = volumes ? z + 10.0f : z;
        for (int c = 0; c < 3; ++c) image.channelData(c)[i] = a * u(rng);
        image.channelData(3)[i] = a;
        image.masks()[i] = volumes ? (rng() | 1) : deep::kMaskFull;
        image.flags()[i] = volumes ? deep::kFlagsNone : deep::kFlagHardSurface;
    }
    image.setHasZBack(true);
    image.setHasMasks(true);
    return image;
}

} // namespace

int main(int argc, char** argv) {
    std::string kind = "volumes";
    int k = 4, maxN = 10000, reps = 1;
    double maxSeconds = 30.0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        if (a == "--kind")
            kind = argv[i + 1];
        else if (a == "--k")
            k = std::atoi(argv[i + 1]);
        else if (a == "--max-n")
            maxN = std::atoi(argv[i + 1]);
        else if (a == "--max-seconds")
            maxSeconds = std::atof(argv[i + 1]);
        else if (a == "--reps")
            reps = std::atoi(argv[i + 1]);
        else {
            std::fprintf(stderr, "bench_collapse_scaling: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    const bool volumes = kind == "volumes";
    std::printf(
        "| samples | kind | K | time | merges | measured cost |\n|---:|---|---:|---:|---:|---:|\n");
    std::vector<double> logN, logT;
    for (int n : {16, 32, 64, 125, 250, 500, 1000, 2000, 4000, 10000}) {
        if (n > maxN) break;
        const deep::DeepImage img = onePixel(n, volumes);
        deep::CollapseOptions o;
        o.threads = 1;
        o.maxSamples = k;
        o.limits.maxPiecesPerPixel = o.limits.maxStepsPerPixel = 0;
        double best = 1e300;
        deep::CollapseStats stats;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            deep::collapse(img, o, &stats);
            best = std::min(
                best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::printf("| %d | %s | %d | %.4f s | %llu | %.3g |\n", n, kind.c_str(), k, best,
                    static_cast<unsigned long long>(stats.limitMerges), stats.maxMergeCost);
        std::fflush(stdout);
        logN.push_back(std::log(double(n)));
        logT.push_back(std::log(std::max(best, 1e-7)));
        if (best > maxSeconds) break;
    }
    // Least-squares slope of log time against log n.
    const double m = double(logN.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < logN.size(); ++i) {
        sx += logN[i], sy += logT[i], sxx += logN[i] * logN[i], sxy += logN[i] * logT[i];
    }
    if (logN.size() >= 2)
        std::printf("\nlog-log slope of time against samples: %.2f\n",
                    (m * sxy - sx * sy) / (m * sxx - sx * sx));
    return 0;
}
