// bench_overlap_pixel: one pixel of N volume (log) samples that all overlap in depth, with random
// masks (64 subpixel groups of about N/2 samples each): flatten time on one thread, with the
// default work limits (done or refused) and with none. Prints a Markdown table. With --hard the
// samples are thick hard surfaces (linear ramps) instead.
//   bench_overlap_pixel [--max-seconds S] [--hard] [N ...]
#include "flatten_inputs.h"

#include <deep/error.h>
#include <deep/flatten.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace {

deep::DeepImage onePixel(int n, bool hard) {
    return bench::makeOverlapPixel(n, hard, true);
}

double threadSeconds() {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Timing {
    double wall = 1e30, cpu = 1e30; // best of the runs, seconds
    bool refused = false;
};

// Best wall-clock and thread CPU time of `reps` runs, and whether the limit refused it.
Timing timed(const std::function<void()>& f, int reps) {
    Timing t;
    for (int r = 0; r < reps && !t.refused; ++r) {
        const auto w0 = std::chrono::steady_clock::now();
        const double c0 = threadSeconds();
        try {
            f();
        } catch (const deep::Error&) {
            t.refused = true;
        }
        t.cpu = std::min(t.cpu, threadSeconds() - c0);
        t.wall = std::min(
            t.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    }
    return t;
}

std::string cell(const Timing& t) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.1f ms (CPU %.1f ms)%s", t.wall * 1e3, t.cpu * 1e3,
                  t.refused ? " refused" : "");
    return buf;
}

} // namespace

int main(int argc, char** argv) {
    double maxSeconds = 20.0; // skip an unlimited run once a smaller N took longer than this
    std::vector<int> sizes;
    bool hard = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--max-seconds") == 0 && i + 1 < argc)
            maxSeconds = std::atof(argv[++i]);
        else if (std::strcmp(argv[i], "--hard") == 0)
            hard = true;
        else if (std::atoi(argv[i]) > 0)
            sizes.push_back(std::atoi(argv[i]));
        else {
            std::fprintf(stderr, "bench_overlap_pixel: unknown argument %s\n", argv[i]);
            return 2;
        }
    }
    if (sizes.empty()) sizes = {1000, 2000, 5000, 10000, 20000};
    deep::WorkLimits none;
    none.maxPiecesPerPixel = none.maxStepsPerPixel = 0;
    std::printf("| samples | flatten, default limits | flatten, no limit |\n|---|---|---|\n");
    double last = 0.0;
    for (int n : sizes) {
        const deep::DeepImage img = onePixel(n, hard);
        auto run = [&](const deep::WorkLimits& l) {
            return timed(
                [&] {
                    deep::FlattenOptions o;
                    o.threads = 1;
                    o.limits = l;
                    deep::flatten(img, o);
                },
                3);
        };
        const auto limited = run(deep::WorkLimits{});
        std::string unlimited = "skipped";
        if (last < maxSeconds) {
            const auto u = run(none);
            last = u.wall;
            unlimited = cell(u);
        }
        std::printf("| %d | %s | %s |\n", n, cell(limited).c_str(), unlimited.c_str());
        std::fflush(stdout);
    }
    return 0;
}
