// bench_collapse: the size / speed / accuracy trade of collapse() (bench/run_collapse.sh runs it).
// For each input and each (keys, K) configuration: samples and file size before and after, the
// collapse time, the flatten time of the result, and the flattened error (max, mean, 99th
// percentile over pixels of the largest |difference| over R, G, B, A), and the same error after
// compositing a probe surface into both images (merge, then flatten), which shows what collapsing
// did to depth: a collapse can leave the flattened image alone and still put samples at the
// wrong depth for later compositing. One JSON line each.
//   bench_collapse [--dense WIDTHxHEIGHT] [--configs NAME,NAME] [--ks K,K] [--reps N]
//                  [--threads N] [--search greedy|queue|both] [--volume-bins on|off|both]
//                  [FILE...]
// --search: how K picks merges (CollapseOptions::search); both: each configuration with each, side
// by side (a "search" field in every line). --volume-bins: CollapseOptions::volumeBins likewise
// (a "bins" field).
#include "collapse_inputs.h"

#include <deep/collapse.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>
#include <deep/merge.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

struct Config {
    std::string name;
    deep::CollapseOptions options;
};

std::vector<Config> configs() {
    std::vector<Config> out;
    deep::CollapseOptions exact;
    out.push_back({"exact", exact});
    deep::CollapseOptions arnold; // depth and alpha tolerance 0.01, colour averaged
    arnold.depthTolerance = 0.01f;
    arnold.depthRelative = true;
    arnold.colorTolerance.reset();
    arnold.alphaTolerance = 0.01f;
    out.push_back({"z0.01rel a0.01", arnold});
    deep::CollapseOptions all = arnold;
    all.colorTolerance = 0.01f;
    out.push_back({"z0.01rel a0.01 c0.01", all});
    deep::CollapseOptions loose = arnold;
    loose.depthTolerance = 0.05f;
    loose.alphaTolerance = 0.05f;
    out.push_back({"z0.05rel a0.05", loose});
    deep::CollapseOptions id; // merge by id only
    id.depthTolerance.reset();
    id.colorTolerance.reset();
    id.alphaTolerance.reset();
    id.byId = true;
    id.idChannel = "id";
    out.push_back({"id", id});
    deep::CollapseOptions depth = id; // merge by depth only
    depth.byId = false;
    depth.depthTolerance = 0.1f;
    out.push_back({"z0.1abs", depth});
    deep::CollapseOptions curvature = id; // id, z 2.0 and 45 degrees of normal
    curvature.depthTolerance = 2.0f;
    curvature.normalTolerance = 45.0f;
    out.push_back({"id z2.0abs n45", curvature});
    return out;
}

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double cpuSeconds() { // of the whole process (every thread): robust to a busy machine
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Timing {
    double wall = 1e300, cpu = 1e300; // best of the repetitions
};

template <typename F>
Timing bestOf(int reps, F&& f) {
    Timing best;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpuSeconds();
        f();
        best.cpu = std::min(best.cpu, cpuSeconds() - c0);
        best.wall = std::min(best.wall, seconds(t0));
    }
    return best;
}

std::uintmax_t writtenSize(const deep::DeepImage& image, const std::string& path) {
    deep::WriteOptions wo; // ZIPS scanline, the toolkit's default
    deep::writeDeepImage(path, image, wo);
    const std::uintmax_t size = std::filesystem::file_size(path);
    std::filesystem::remove(path);
    return size;
}

struct Selection {
    std::vector<std::string> configs; // empty = all
    std::vector<int> ks{0, 1, 2, 4, 8, 16};
    std::vector<deep::CollapseSearch> searches{deep::CollapseSearch::Greedy};
    std::vector<bool> bins{true}; // CollapseOptions::volumeBins
};

const char* searchName(deep::CollapseSearch s) {
    return s == deep::CollapseSearch::Queue ? "queue" : "greedy";
}

std::vector<std::string> splitList(const std::string& s) {
    std::vector<std::string> out;
    std::size_t start = 0;
    for (;;) {
        const std::size_t comma = s.find(',', start);
        out.push_back(
            s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (comma == std::string::npos) return out;
        start = comma + 1;
    }
}

deep::DeepImage withProbe(const deep::DeepImage& image, const deep::DeepImage& probe) {
    return deep::merge({&image, &probe});
}

void run(const std::string& name, const deep::DeepImage& in, const Selection& sel, int reps,
         int threads) {
    const std::string temp = (std::filesystem::temp_directory_path() /
                              ("bench_collapse_" + std::to_string(getpid()) + ".exr"))
                                 .string();
    std::vector<std::string> rgba;
    for (const char* c : {"R", "G", "B", "A"})
        if (in.findChannel(c) >= 0) rgba.push_back(c);
    const std::uintmax_t inBytes = writtenSize(in, temp);
    deep::FlattenOptions fo;
    fo.threads = threads;
    const Timing flattenIn = bestOf(reps, [&] { deep::flatten(in, fo); });
    const bool hasId = in.findChannel("id") >= 0;
    const bool hasNormals = in.findChannel("N.x") >= 0;
    const deep::DeepImage probe = bench::makeProbe(in);
    const deep::DeepImage inProbed = withProbe(in, probe);
    for (const Config& c : configs()) {
        if ((c.options.byId && !hasId) || (c.options.normalTolerance && !hasNormals)) continue;
        if (!sel.configs.empty() &&
            std::find(sel.configs.begin(), sel.configs.end(), c.name) == sel.configs.end())
            continue;
        for (int k : sel.ks)
            for (std::size_t run = 0; run < sel.searches.size() * sel.bins.size(); ++run) {
                const deep::CollapseSearch search = sel.searches[run / sel.bins.size()];
                const bool bins = sel.bins[run % sel.bins.size()];
                if (k == 0 && run > 0) continue; // no limit: no search
                deep::CollapseOptions o = c.options;
                o.maxSamples = k;
                o.search = search;
                o.volumeBins = bins;
                o.threads = threads;
                deep::DeepImage out;
                deep::CollapseStats stats;
                const Timing collapseTime =
                    bestOf(reps, [&] { out = deep::collapse(in, o, &stats); });
                const Timing flattenOut = bestOf(reps, [&] { deep::flatten(out, fo); });
                const deep::FlattenDifference d = deep::flattenDifference(in, out, {rgba, threads});
                const deep::FlattenDifference dp =
                    deep::flattenDifference(inProbed, withProbe(out, probe), {rgba, threads});
                const unsigned long long outBytes = writtenSize(out, temp);
                std::printf("{\"input\":\"%s\",\"config\":\"%s\",\"k\":%d,\"search\":\"%s\","
                            "\"bins\":%s,\"pixels\":%zu,",
                            name.c_str(), c.name.c_str(), k, searchName(search),
                            bins ? "true" : "false", in.pixelCount());
                std::printf("\"samples_in\":%llu,\"samples_out\":%llu,\"bytes_in\":%llu,\"bytes_"
                            "out\":%llu,",
                            (unsigned long long)stats.inputSamples,
                            (unsigned long long)stats.outputSamples, (unsigned long long)inBytes,
                            outBytes);
                std::printf(
                    "\"collapse_s\":%.6f,\"collapse_cpu_s\":%.6f,\"flatten_in_s\":%.6f,"
                    "\"flatten_in_cpu_s\":%.6f,\"flatten_out_s\":%.6f,\"flatten_out_cpu_s\":%.6f,",
                    collapseTime.wall, collapseTime.cpu, flattenIn.wall, flattenIn.cpu,
                    flattenOut.wall, flattenOut.cpu);
                std::printf("\"max\":%.9g,\"mean\":%.9g,\"p99\":%.9g,\"probe_max\":%.9g,\"probe_"
                            "mean\":%.9g,"
                            "\"probe_p99\":%.9g,",
                            d.max, d.mean, d.p99, dp.max, dp.mean, dp.p99);
                std::printf(
                    "\"merges\":%llu,\"over_limit\":%llu,\"repairs\":%llu,\"threads\":%d}\n",
                    (unsigned long long)stats.limitMerges,
                    (unsigned long long)stats.pixelsOverLimit,
                    (unsigned long long)stats.layeringRepairs, threads);
                std::fflush(stdout);
            }
    }
}

} // namespace

int main(int argc, char** argv) {
    int reps = 1, threads = 0, width = 0, height = 0;
    std::vector<std::string> files;
    Selection sel;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--dense" && i + 1 < argc)
            std::sscanf(argv[++i], "%dx%d", &width, &height);
        else if (a == "--reps" && i + 1 < argc)
            reps = std::max(1, std::atoi(argv[++i]));
        else if (a == "--threads" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else if (a == "--configs" && i + 1 < argc)
            sel.configs = splitList(argv[++i]);
        else if (a == "--ks" && i + 1 < argc) {
            sel.ks.clear();
            for (const std::string& k : splitList(argv[++i]))
                sel.ks.push_back(std::atoi(k.c_str()));
        } else if (a == "--volume-bins" && i + 1 < argc) {
            const std::string v = argv[++i];
            sel.bins.clear();
            if (v == "on" || v == "both") sel.bins.push_back(true);
            if (v == "off" || v == "both") sel.bins.push_back(false);
            if (sel.bins.empty()) {
                std::fprintf(stderr, "bench_collapse: --volume-bins takes on, off or both\n");
                return 2;
            }
        } else if (a == "--search" && i + 1 < argc) {
            const std::string v = argv[++i];
            sel.searches.clear();
            if (v == "greedy" || v == "both") sel.searches.push_back(deep::CollapseSearch::Greedy);
            if (v == "queue" || v == "both") sel.searches.push_back(deep::CollapseSearch::Queue);
            if (sel.searches.empty()) {
                std::fprintf(stderr, "bench_collapse: --search takes greedy, queue or both\n");
                return 2;
            }
        } else
            files.push_back(a);
    }
    try {
        if (width > 0 && height > 0)
            run("dense " + std::to_string(width) + "x" + std::to_string(height),
                bench::makeDenseHits(width, height), sel, reps, threads);
        for (const std::string& f : files)
            run(std::filesystem::path(f).filename().string(), deep::readDeepImage(f), sel, reps,
                threads);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_collapse: %s\n", e.what());
        return 1;
    }
    return 0;
}
