// bench_read_flatten: the C++ side of bench/python_overhead.py. Times readDeepImage + flatten of
// one file, as libdeep.read + libdeep.flatten do from Python, and writes the heavy input file.
//   bench_read_flatten --make FILE          writes bench::makeScene(MaskedOverlapping), 1024x576x8
//   bench_read_flatten FILE REPS THREADS    one line a repetition: the wall-clock ms of the read
//                                           and of the flatten, then the process CPU ms of each
#include "flatten_inputs.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

int main(int argc, char** argv) {
    using Clock = std::chrono::steady_clock;
    const auto cpuMs = [] {
        timespec t{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
        return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
    };
    if (argc == 3 && std::string(argv[1]) == "--make") {
        deep::writeDeepImage(argv[2], bench::makeScene(bench::Scene::MaskedOverlapping));
        return 0;
    }
    if (argc != 4) {
        std::fprintf(stderr, "usage: bench_read_flatten --make FILE | FILE REPS THREADS\n");
        return 2;
    }
    const int reps = std::atoi(argv[2]), threads = std::atoi(argv[3]);
    for (int r = 0; r < reps; ++r) {
        deep::ReadOptions ro;
        ro.threads = threads;
        const double c0 = cpuMs();
        const auto t0 = Clock::now();
        const deep::DeepImage image = deep::readDeepImage(argv[1], ro);
        const auto t1 = Clock::now();
        const double c1 = cpuMs();
        deep::FlattenOptions fo;
        fo.threads = threads;
        const deep::FlatImage flat = deep::flatten(image, fo);
        const auto t2 = Clock::now();
        const double c2 = cpuMs();
        const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
        std::printf("%.3f %.3f %.3f %.3f\n", ms(t1 - t0), ms(t2 - t1), c1 - c0, c2 - c1);
        std::fflush(stdout);
    }
    return 0;
}
