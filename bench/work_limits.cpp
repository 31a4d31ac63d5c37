// bench_work_limits: what the per-pixel work limits (deep/work_limits.h) cost and save. One pixel
// of N samples that all overlap, as volumes or as hard surfaces with random masks (64 subpixel
// groups): the time of tidy, flatten, holdout and recolor (with --target-alpha) with the default
// limits (refused or done) and with no limit, one thread; then collapse to K = 4 of masked volumes
// (random masks, the slow case of the sample limit). Prints the Markdown table of
// docs/robustness.md.
//   bench_work_limits [--max-unlimited-seconds S] [--collapse-only]
#include "flatten_inputs.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/flags.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/recolor.h>
#include <deep/tidy.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace {

deep::DeepImage onePixel(int n, bool hard, bool masked = false) {
    return bench::makeOverlapPixel(n, hard, masked);
}

// Seconds taken, and whether the limit refused it.
std::pair<double, bool> timed(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    bool refused = false;
    try {
        f();
    } catch (const deep::Error&) {
        refused = true;
    }
    return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), refused};
}

std::string cell(std::pair<double, bool> r) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f s%s", r.first, r.second ? " (refused)" : "");
    return buf;
}

} // namespace

int main(int argc, char** argv) {
    double maxUnlimited = 20.0; // skip the unlimited run once a smaller N took longer than this
    bool collapseOnly = false;  // only the collapse rows
    for (int i = 1; i < argc; ++i) {
        if (i + 1 < argc && std::strcmp(argv[i], "--max-unlimited-seconds") == 0)
            maxUnlimited = std::atof(argv[i + 1]);
        if (std::strcmp(argv[i], "--collapse-only") == 0) collapseOnly = true;
    }
    deep::WorkLimits none;
    none.maxPiecesPerPixel = none.maxStepsPerPixel = 0;
    std::printf("| samples | kind | op | default limits | no limit |\n|---|---|---|---|---|\n");
    for (bool hard : {false, true}) {
        if (collapseOnly) break;
        double lastUnlimited[4] = {0, 0, 0, 0};
        const std::vector<int> sizes =
            hard ? std::vector<int>{100, 200, 400, 800} : std::vector<int>{500, 1000, 2000, 4000};
        for (int n : sizes) {
            const deep::DeepImage img = onePixel(n, hard);
            const deep::DeepImage mask = onePixel(1, false);
            deep::FlatImage beauty(img.dataWindow(), img.dataWindow(), {"R", "A"});
            beauty.at(0, 0, 0) = 0.25f;
            beauty.at(1, 0, 0) = 0.5f;
            const char* names[4] = {"tidy", "flatten", "holdout", "recolor --target-alpha"};
            for (int op = 0; op < 4; ++op) {
                auto run = [&](const deep::WorkLimits& l) {
                    return timed([&] {
                        if (op == 0) deep::tidy(img, {1, l, {}}, nullptr);
                        if (op == 1) {
                            deep::FlattenOptions o;
                            o.threads = 1;
                            o.limits = l;
                            deep::flatten(img, o);
                        }
                        if (op == 2) {
                            deep::HoldoutOptions o;
                            o.threads = 1;
                            o.limits = l;
                            deep::holdout(img, mask, o);
                        }
                        if (op == 3) {
                            deep::RecolorOptions o;
                            o.threads = 1;
                            o.targetAlpha = true;
                            o.limits = l;
                            deep::recolor(img, beauty, o);
                        }
                    });
                };
                const auto limited = run(deep::WorkLimits{});
                std::string unlimited = "skipped";
                if (lastUnlimited[op] < maxUnlimited) {
                    const auto u = run(none);
                    lastUnlimited[op] = u.first;
                    unlimited = cell(u);
                }
                std::printf("| %d | %s | %s | %s | %s |\n", n,
                            hard ? "masked hard surfaces" : "volumes", names[op],
                            cell(limited).c_str(), unlimited.c_str());
                std::fflush(stdout);
            }
        }
    }
    double lastUnlimited = 0.0;
    for (int n : {50, 100, 200, 400, 800, 1600, 3200}) {
        const deep::DeepImage img = onePixel(n, false, true);
        auto run = [&](const deep::WorkLimits& l) {
            return timed([&] {
                deep::CollapseOptions o;
                o.threads = 1;
                o.maxSamples = 4;
                o.limits = l;
                deep::collapse(img, o);
            });
        };
        const auto limited = run(deep::WorkLimits{});
        std::string unlimited = "skipped";
        if (lastUnlimited < maxUnlimited) {
            const auto u = run(none);
            lastUnlimited = u.first;
            unlimited = cell(u);
        }
        std::printf("| %d | masked volumes | collapse --max-samples 4 | %s | %s |\n", n,
                    cell(limited).c_str(), unlimited.c_str());
        std::fflush(stdout);
    }
    return 0;
}
