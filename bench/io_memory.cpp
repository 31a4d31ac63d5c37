// Peak memory of one read, one read a process: bench_io_memory READER FILE prints one JSON line
// with the resident set before the read, the peak after it (getrusage), the file's decoded size
// and, for libdeep, the bytes the DeepImage holds. READER: libdeep, openexr, oiio.
#include "io_peers.h"

#include <deep/exr_io.h>

#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace {

long residentKiB() {
    std::ifstream statm("/proc/self/statm");
    long pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * 4; // 4 KiB pages on x86-64 Linux
}

long peakKiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: bench_io_memory libdeep|openexr|oiio FILE\n");
        return 2;
    }
    const std::string reader = argv[1], path = argv[2];
    try {
        const bool tiled = bench::isDeepTiled(path);
        const long before = residentKiB();
        std::size_t imageBytes = 0;
        std::uint64_t samples = 0;
        if (reader == "libdeep") {
            const deep::DeepImage image = deep::readDeepImage(path);
            imageBytes = image.memoryBytes();
            samples = image.sampleCount();
        } else if (reader == "openexr") {
            bench::usePeerThreads(bench::allThreads());
            samples = bench::readOpenExrLoop(path, tiled, bench::allThreads());
        } else if (reader == "oiio") {
            samples = bench::readOiio(path, bench::allThreads());
        } else {
            std::fprintf(stderr, "bench_io_memory: unknown reader %s\n", reader.c_str());
            return 2;
        }
        const long peak = peakKiB();
        const bench::FileStats s = bench::fileStats(path); // after: it allocates too
        std::printf("{\"reader\": \"%s\", \"file\": \"%s\", \"rss_before_kib\": %ld, "
                    "\"peak_kib\": %ld, \"decoded_bytes\": %llu, \"image_bytes\": %zu, "
                    "\"samples\": %llu}\n",
                    reader.c_str(), path.c_str(), before, peak,
                    static_cast<unsigned long long>(s.decodedBytes), imageBytes,
                    static_cast<unsigned long long>(samples));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_io_memory: %s: %s\n", path.c_str(), e.what());
        return 1;
    }
    return 0;
}
