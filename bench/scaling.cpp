// How libdeep's costs grow with the work: flatten, merge (two images) and an EXR write + read,
// against samples per pixel (fixed size) and against image size (fixed samples per pixel), on one
// thread and on all cores. One JSON object a line on stdout (bench/run_all.sh plots them).
//   bench_scaling SCRATCH_DIR [--quick] [--axis spp|spp_overlapping|size] [--reps N]
//       [--overlapping-spp N,N,...] [--overlapping-size N]
// (--reps: best of N runs a measurement; default 1 with --quick, else 3; --overlapping-spp: the
// samples a pixel of the spp_overlapping axis, default 1,4,16,64,100; --overlapping-size: its
// image's width and height, default 64)
#include "flatten_inputs.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/mask.h>
#include <deep/merge.h>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

namespace {

double processSeconds() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Best wall-clock time of `reps` runs; with `cpu`, also the best CPU time of the process over a
// run (what a one-thread run costs on a loaded machine, where the wall clock counts the waits).
double seconds(const std::function<void()>& fn, int reps, double* cpu = nullptr) {
    double best = 1e30;
    if (cpu) *cpu = 1e30;
    for (int r = 0; r < reps; ++r) {
        const double c = processSeconds();
        const auto t = std::chrono::steady_clock::now();
        fn();
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count());
        if (cpu) *cpu = std::min(*cpu, processSeconds() - c);
    }
    return best;
}

// The exact model's unit of work: over every pixel, the samples of each subpixel group (the
// subpixels that every sample either covers or misses, as flatten() partitions them), summed.
std::size_t groupSamples(const deep::DeepImage& image) {
    std::size_t total = 0;
    std::vector<deep::Mask> groups;
    for (std::size_t p = 0; p < image.pixelCount(); ++p) {
        const deep::SampleRange r = image.samples(p);
        groups.assign(1, deep::kMaskFull);
        for (std::size_t i = r.begin; i < r.end(); ++i) {
            const deep::Mask m = deep::effectiveMask(image.masks()[i]);
            for (std::size_t g = 0, ng = groups.size(); g < ng; ++g)
                if ((groups[g] & m) && (groups[g] & ~m)) {
                    groups.push_back(groups[g] & ~m);
                    groups[g] &= m;
                }
        }
        for (deep::Mask g : groups)
            for (std::size_t i = r.begin; i < r.end(); ++i)
                total += (deep::effectiveMask(image.masks()[i]) & g) != 0;
    }
    return total;
}

void measure(const std::string& axis, bench::Scene scene, int width, int height, int spp,
             const std::string& scratch, int reps) {
    const deep::DeepImage a = bench::makeScene(scene, width, height, spp, 1);
    const deep::DeepImage b = bench::makeScene(scene, width, height, spp, 2);
    const std::string path =
        scratch + "/scaling_" + std::to_string(width) + "_" + std::to_string(spp) + ".exr";
    const std::size_t work = groupSamples(a);
    for (int threads : {1, int(tbb::info::default_concurrency())}) {
        deep::FlattenOptions fo;
        fo.threads = threads;
        deep::MergeOptions mo;
        mo.threads = threads;
        deep::WriteOptions wo;
        wo.threads = threads;
        deep::ReadOptions ro;
        ro.threads = threads;
        double flattenCpu = 0.0;
        const double flatten = seconds([&] { deep::flatten(a, fo); }, reps, &flattenCpu);
        const double merge = seconds([&] { deep::merge({&a, &b}, mo); }, reps);
        const double write = seconds([&] { deep::writeDeepImage(path, a, wo); }, reps);
        const double read = seconds([&] { deep::readDeepImage(path, ro); }, reps);
        std::printf("{\"axis\": \"%s\", \"width\": %d, \"height\": %d, \"spp\": %d, \"samples\": "
                    "%zu, \"bytes\": %zu, "
                    "\"threads\": %d, \"flatten\": %.6f, \"merge\": %.6f, \"write\": %.6f, "
                    "\"read\": %.6f, \"group_samples\": %zu, \"flatten_cpu\": %.6f, "
                    "\"file\": \"%s\"}\n",
                    axis.c_str(), width, height, spp, a.sampleCount(), a.memoryBytes(), threads,
                    flatten, merge, write, read, work, flattenCpu, path.c_str());
        std::fflush(stdout);
    }
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_scaling SCRATCH_DIR [--quick] [--axis "
                             "spp|spp_overlapping|size] [--reps N] [--overlapping-spp N,N,...] "
                             "[--overlapping-size N]\n");
        return 2;
    }
    bool quick = false;
    int reps = 0;     // 0: the default for the settings
    std::string only; // one axis only, when given
    std::vector<int> overlapping{1, 4, 16, 64, 100};
    int overlappingSize = 64;
    for (int i = 2; i < argc; ++i) {
        if (std::string(argv[i]) == "--quick")
            quick = true;
        else if (std::string(argv[i]) == "--axis" && i + 1 < argc)
            only = argv[++i];
        else if (std::string(argv[i]) == "--reps" && i + 1 < argc && std::atoi(argv[i + 1]) > 0)
            reps = std::atoi(argv[++i]);
        else if (std::string(argv[i]) == "--overlapping-size" && i + 1 < argc &&
                 std::atoi(argv[i + 1]) > 0)
            overlappingSize = std::atoi(argv[++i]);
        else if (std::string(argv[i]) == "--overlapping-spp" && i + 1 < argc) {
            overlapping.clear();
            for (const char* p = argv[++i]; *p;) {
                char* end = nullptr;
                const long v = std::strtol(p, &end, 10);
                if (end == p || v <= 0) {
                    std::fprintf(stderr, "bench_scaling: bad --overlapping-spp list\n");
                    return 2;
                }
                overlapping.push_back(int(v));
                p = *end == ',' ? end + 1 : end;
            }
        } else {
            std::fprintf(stderr, "bench_scaling: unknown argument %s\n", argv[i]);
            return 2;
        }
    }
    auto wanted = [&](const char* axis) { return only.empty() || only == axis; };
    if (reps == 0) reps = quick ? 1 : 3;
    const std::vector<int> spps =
        quick ? std::vector<int>{1, 10, 100, 1000} : std::vector<int>{1, 4, 16, 64, 256, 1000};
    // Disjoint depths with partial masks (what a renderer writes after collapsing), then the worst
    // case: every sample of a pixel overlapping every other in depth (exact overlap handling is
    // quadratic in the overlapping samples of a subpixel), to 100 a pixel.
    if (wanted("spp"))
        for (int spp : spps)
            measure("spp", bench::Scene::MaskedNoOverlap, 64, 64, spp, argv[1], reps);
    if (wanted("spp_overlapping"))
        for (int spp : overlapping)
            measure("spp_overlapping", bench::Scene::MaskedOverlapping, overlappingSize,
                    overlappingSize, spp, argv[1], reps);
    const std::vector<int> sizes =
        quick ? std::vector<int>{64, 128, 256, 512} : std::vector<int>{64, 128, 256, 512, 1024};
    if (wanted("size"))
        for (int size : sizes)
            measure("size", bench::Scene::MaskedNoOverlap, size, size, 8, argv[1], reps);
    return 0;
}
