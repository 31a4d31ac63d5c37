// bench_collapse_scaling: the cost of the sample limit K in one pixel as its samples grow. One
// pixel of n samples: overlapping masked volumes (random masks, fronts spread over [0, 1), each
// 10 deep, so all overlap) or full-mask points at random depths; collapse() to K (default 4; 0:
// no limit), exact keys (or --keys recommended: the preset's tolerances, with this K), the
// queue's volume bins on (CollapseOptions::volumeBins; --volume-bins off), one thread, limits off.
// Per n: the best of --reps times (wall and CPU) and the flattened error (largest |difference| over
// R, G, B, A); then the log-log slope of CPU time against n over the rows. Stops growing n once a
// run took longer than --max-seconds.
//   bench_collapse_scaling [--kind volumes|points] [--k K] [--max-n N] [--max-seconds S]
//                          [--reps R] [--search greedy|queue|both] [--min-n N] [--error off]
//                          [--keys exact|recommended] [--volume-bins on|off]
// --search both (the default): each n with the exact greedy (CollapseSearch::Greedy, until it
// passes --max-seconds) and with the queue, side by side.
#include <deep/collapse.h>
#include <deep/flags.h>
#include <deep/flatten.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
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

// Largest |difference| over R, G, B, A of the two flattened pixels (no work limits: the input
// pixel is built to be expensive).
double flattenedError(const deep::DeepImage& a, const deep::DeepImage& b) {
    deep::FlattenOptions fo;
    fo.threads = 1;
    fo.depth = false;
    fo.channels = {"R", "G", "B", "A"};
    fo.limits.maxPiecesPerPixel = fo.limits.maxStepsPerPixel = 0;
    const deep::FlatImage fa = deep::flatten(a, fo), fb = deep::flatten(b, fo);
    double error = 0.0;
    for (int c = 0; c < 4; ++c)
        error = std::max(error, std::fabs(double(fa.plane(c)[0]) - double(fb.plane(c)[0])));
    return error;
}

} // namespace

int main(int argc, char** argv) {
    std::string kind = "volumes", search = "both", keys = "exact";
    bool bins = true;
    int minN = 0;
    bool withError = true;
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
        else if (a == "--search")
            search = argv[i + 1];
        else if (a == "--min-n")
            minN = std::atoi(argv[i + 1]);
        else if (a == "--keys")
            keys = argv[i + 1];
        else if (a == "--volume-bins")
            bins = std::string(argv[i + 1]) != "off";
        else if (a == "--error")
            withError = std::string(argv[i + 1]) != "off";
        else {
            std::fprintf(stderr, "bench_collapse_scaling: unknown option %s\n", a.c_str());
            return 2;
        }
    }
    const bool volumes = kind == "volumes";
    const bool runGreedy = search != "queue", runQueue = search != "greedy";
    std::printf("| samples | kind | K | greedy time | queue time | greedy error | queue error |\n"
                "|---:|---|---:|---:|---:|---:|---:|\n");
    struct Series {
        std::vector<double> logN, logT;
        bool stopped = false;
    } series[2];
    for (int n : {16, 32, 64, 125, 250, 500, 1000, 2000, 4000, 10000}) {
        if (n > maxN) break;
        if (n < minN) continue;
        const deep::DeepImage img = onePixel(n, volumes);
        std::string cells[2][2] = {{"", ""}, {"", ""}}; // time, error per search
        for (int q = 0; q < 2; ++q) {
            Series& sr = series[q];
            if ((q == 0 && !runGreedy) || (q == 1 && !runQueue) || sr.stopped) continue;
            deep::CollapseOptions o = keys == "recommended" ? deep::CollapseOptions::recommended()
                                                            : deep::CollapseOptions::exact();
            o.volumeBins = bins;
            o.threads = 1;
            o.maxSamples = k;
            o.search = q == 0 ? deep::CollapseSearch::Greedy : deep::CollapseSearch::Queue;
            o.limits.maxPiecesPerPixel = o.limits.maxStepsPerPixel = 0;
            double best = 1e300, bestCpu = 1e300;
            deep::DeepImage out;
            for (int r = 0; r < reps; ++r) {
                const auto t0 = std::chrono::steady_clock::now();
                const std::clock_t c0 = std::clock();
                out = deep::collapse(img, o);
                bestCpu = std::min(bestCpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
                best = std::min(
                    best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            const double error = withError ? flattenedError(img, out) : 0.0;
            char buf[64];
            std::snprintf(buf, sizeof buf, "%.4f s (cpu %.4f s)", best, bestCpu);
            cells[q][0] = buf;
            std::snprintf(buf, sizeof buf, "%.3g", error);
            cells[q][1] = buf;
            sr.logN.push_back(std::log(double(n)));
            sr.logT.push_back(std::log(std::max(bestCpu, 1e-7)));
            if (best > maxSeconds) sr.stopped = true;
        }
        if (cells[0][0].empty() && cells[1][0].empty()) break;
        std::printf("| %d | %s | %d | %s | %s | %s | %s |\n", n, kind.c_str(), k,
                    cells[0][0].c_str(), cells[1][0].c_str(), cells[0][1].c_str(),
                    cells[1][1].c_str());
        std::fflush(stdout);
    }
    // Least-squares slope of log time against log n, per search.
    for (int q = 0; q < 2; ++q) {
        const Series& sr = series[q];
        const double m = double(sr.logN.size());
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (std::size_t i = 0; i < sr.logN.size(); ++i) {
            sx += sr.logN[i], sy += sr.logT[i], sxx += sr.logN[i] * sr.logN[i],
                sxy += sr.logN[i] * sr.logT[i];
        }
        if (sr.logN.size() >= 2)
            std::printf("\n%s: log-log slope of time against samples: %.2f\n",
                        q == 0 ? "greedy" : "queue", (m * sxy - sx * sy) / (m * sxx - sx * sx));
    }
    return 0;
}
