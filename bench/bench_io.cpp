// Read and write throughput of libdeep's deep OpenEXR I/O beside its peers, on the largest
// third-party deep files and the generated frames named in DEEP_BENCH_IO_FILES (see io_peers.h for
// what each peer does). Names are
//   read/<file>/<reader>/t<threads>    reader: libdeep, openexr, oiio, decode, zlib
//   write/<file>/<writer>/t<threads>   writer: libdeep, openexr, oiio (all ZIPS)
// t1 is one thread, tN every core. Counters: samples/s and bytes_per_second (decoded bytes: the
// decompressed sample data plus the count table), both over wall-clock time; the CPU column is
// the whole process's. bench/run_io.sh turns a run into ratios.
#include "io_peers.h"

#include <deep/exr_io.h>

#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

struct BenchFile {
    std::string name, path;
    bench::FileStats stats;
};

std::vector<BenchFile> benchFiles() {
    const char* relative[] = {
        "openexr-images/LeftView_Trunks.exr",
        "openexr-images/LowResLeftView_Leaves.exr",
        "openexr-images/LowResLeftView_Balls.exr",
        "openexr-images/LowResLeftView_Trunks.exr",
        "exrflatten/sample1.exr",
        "exrflatten/sample2.exr",
        "exrflatten/sample3a.exr",
        "exrflatten/sample3b.exr",
        "oiio/testsuite_oiiotool-deep_src_deepalpha.exr",
    };
    std::vector<BenchFile> files;
    for (const char* r : relative) {
        const fs::path p = fs::path(DEEP_SHARED_DATA) / r;
        if (!fs::exists(p)) continue;
        std::string name = p.stem().string();
        if (name.rfind("testsuite_oiiotool-deep_src_", 0) == 0) name = "oiio_" + name.substr(28);
        files.push_back({name, p.string(), bench::fileStats(p.string())});
    }
    // Generated frames (bench/run_io.sh makes one with bench_stream --make), colon-separated.
    if (const char* extra = std::getenv("DEEP_BENCH_IO_FILES")) {
        std::string list = extra;
        for (std::size_t a = 0; a <= list.size();) {
            const std::size_t b = std::min(list.find(':', a), list.size());
            const fs::path p = list.substr(a, b - a);
            if (!p.empty() && fs::exists(p))
                files.push_back({p.stem().string(), p.string(), bench::fileStats(p.string())});
            a = b + 1;
        }
    }
    return files;
}

std::string scratch(const std::string& name) {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("libdeep-bench-" + std::to_string(getpid()));
        fs::create_directories(d);
        return d;
    }();
    return (dir / name).string();
}

void setCounters(benchmark::State& state, const bench::FileStats& s) {
    state.counters["samples/s"] =
        benchmark::Counter(double(s.samples), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["samples"] = double(s.samples);
    state.counters["decoded_bytes"] = double(s.decodedBytes);
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(s.decodedBytes));
}

template <typename Read>
void readBench(benchmark::State& state, const BenchFile& f, Read&& read) {
    for (auto _ : state) {
        const std::uint64_t n = read();
        if (n != f.stats.samples) {
            state.SkipWithError("wrong sample count");
            break;
        }
        benchmark::DoNotOptimize(n);
    }
    setCounters(state, f.stats);
}

template <typename Write>
void writeBench(benchmark::State& state, const BenchFile& f, const std::string& out,
                Write&& write) {
    for (auto _ : state) write();
    setCounters(state, f.stats);
    fs::remove(out);
}

void registerFile(const BenchFile& f, int threads) {
    const std::string t = "/t" + std::to_string(threads);
    auto reg = [](const std::string& name, auto&& fn) {
        // CPU time of the whole process: with one thread it is the work wherever it runs (a
        // library may hand it to a pool thread), unaffected by other processes on the machine.
        benchmark::RegisterBenchmark(name.c_str(), fn)
            ->UseRealTime()
            ->MeasureProcessCPUTime()
            ->Unit(benchmark::kMillisecond);
    };
    const std::string r = "read/" + f.name + "/";
    reg(r + "libdeep" + t, [=](benchmark::State& s) {
        deep::ReadOptions o;
        o.threads = threads;
        readBench(s, f,
                  [&] { return std::uint64_t(deep::readDeepImage(f.path, o).sampleCount()); });
    });
    reg(r + "openexr" + t, [=](benchmark::State& s) {
        bench::usePeerThreads(threads);
        readBench(s, f, [&] { return bench::readOpenExrLoop(f.path, f.stats.tiled, threads); });
    });
    reg(r + "oiio" + t, [=](benchmark::State& s) {
        bench::usePeerThreads(threads);
        readBench(s, f, [&] { return bench::readOiio(f.path, threads); });
    });
    reg(r + "decode" + t, [=](benchmark::State& s) {
        readBench(s, f, [&] { return bench::decodeCore(f.path, threads); });
    });
    reg(r + "zlib" + t, [=](benchmark::State& s) {
        const bench::FileStats stats = f.stats;
        for (auto _ : s) benchmark::DoNotOptimize(bench::decodeZlib(f.path, threads));
        setCounters(s, stats);
    });

    const std::string w = "write/" + f.name + "/";
    reg(w + "libdeep" + t, [=](benchmark::State& s) {
        const deep::DeepImage image = deep::readDeepImage(f.path);
        deep::WriteOptions o;
        o.compression = deep::Compression::Zips;
        o.threads = threads;
        if (f.stats.tiled && image.header().hasTileDescription()) {
            o.tiled = true;
            o.tileWidth = int(image.header().tileDescription().xSize);
            o.tileHeight = int(image.header().tileDescription().ySize);
        }
        const std::string out = scratch(f.name + "_libdeep.exr");
        writeBench(s, f, out, [&] { deep::writeDeepImage(out, image, o); });
    });
    reg(w + "openexr" + t, [=](benchmark::State& s) {
        const bench::ExrNative image = bench::loadExrNative(f.path);
        bench::usePeerThreads(threads);
        const std::string out = scratch(f.name + "_openexr.exr");
        writeBench(s, f, out, [&] { bench::writeOpenExrLoop(image, out, threads); });
    });
    reg(w + "oiio" + t, [=](benchmark::State& s) {
        const bench::OiioDeep image = bench::loadOiio(f.path);
        bench::usePeerThreads(threads);
        const std::string out = scratch(f.name + "_oiio.exr");
        writeBench(s, f, out, [&] { bench::writeOiio(image, out, threads); });
    });
}

} // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    std::vector<int> threadCounts{1};
    if (bench::allThreads() > 1) threadCounts.push_back(bench::allThreads());
    for (const BenchFile& f : benchFiles())
        for (int t : threadCounts) registerFile(f, t);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::error_code ec;
    fs::remove_all(fs::path(scratch("x")).parent_path(), ec);
    return 0;
}
