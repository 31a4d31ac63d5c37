// Flatten throughput and the numeric-vs-analytic trade. Names are
//   flatten/<input>/<who>/t<threads>      time of flattening in-memory data only
//       who: libdeep (box filter), libdeep_gaussian (3-pixel Gaussian), oiio
//       (ImageBufAlgo::flatten)
//   readflatten/<input>/<who>/t<threads>  read + decode + flatten of a file
//       who: libdeep (readDeepImage + flatten), openexr (Imf::RgbaInputFile::readPixels, which
//       composites through CompositeDeepScanLine)
//   read/<input>/libdeep/t<threads>       readDeepImage alone, to split readflatten
//   accuracy/<mode>                       the accuracy set flattened in one thread
// <input> is a legacy file stem or gen_<scene> (flatten_inputs.h). t1 is one thread, tN every
// core; t1 work runs on the calling thread, so its cpu_time holds on a busy machine. Counters:
// samples/s; on peers "max_err" = max |peer - libdeep| over RGBA; on accuracy runs max and mean
// |numeric - analytic| per pixel subset, and against an N=4096 reference. bench/run_flatten.sh
// turns a run into docs/results/performance-flatten.md.
#include "flatten_inputs.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <OpenEXR/ImfRgbaFile.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

int allThreads() {
    return int(std::max(1u, std::thread::hardware_concurrency()));
}

void setPeerThreads(int threads) {
    Imf::setGlobalThreadCount(threads == 1 ? 0 : threads);
    OIIO::attribute("threads", threads);
    OIIO::attribute("exr_threads", threads == 1 ? 0 : threads);
}

std::string scratchPath(const std::string& name) {
    static const fs::path dir = [] {
        fs::path d =
            fs::temp_directory_path() / ("libdeep-bench-flatten-" + std::to_string(getpid()));
        fs::create_directories(d);
        return d;
    }();
    return (dir / name).string();
}

// One input: the image in memory, and a file for the peers that read files.
struct Input {
    std::string name, path;
    deep::DeepImage image;
    std::unique_ptr<OIIO::ImageBuf> oiio;       // deep, float, loaded on first use
    std::unique_ptr<deep::FlatImage> reference; // libdeep's result, for the peers' max_err
};

std::map<std::string, std::unique_ptr<Input>>& inputs() {
    static std::map<std::string, std::unique_ptr<Input>> all;
    return all;
}

Input& fileInput(const std::string& name, const std::string& path) {
    auto& slot = inputs()[name];
    if (!slot) {
        slot = std::make_unique<Input>();
        slot->name = name;
        slot->path = path;
        slot->image = deep::readDeepImage(path);
    }
    return *slot;
}

Input& sceneInput(bench::Scene s, bool needFile) {
    const std::string name = "gen_" + bench::sceneName(s);
    auto& slot = inputs()[name];
    if (!slot) {
        slot = std::make_unique<Input>();
        slot->name = name;
        slot->image = bench::makeScene(s);
    }
    if (needFile && slot->path.empty()) {
        slot->path = scratchPath(name + ".exr");
        deep::writeDeepImage(slot->path, slot->image);
    }
    return *slot;
}

const OIIO::ImageBuf& oiioDeep(Input& in) {
    if (!in.oiio) {
        in.oiio = std::make_unique<OIIO::ImageBuf>(in.path);
        if (!in.oiio->read(0, 0, true, OIIO::TypeFloat) || !in.oiio->deep())
            throw std::runtime_error(
                in.path + ": OpenImageIO cannot read it as deep: " + in.oiio->geterror());
    }
    return *in.oiio;
}

const deep::FlatImage& reference(Input& in) {
    if (!in.reference) in.reference = std::make_unique<deep::FlatImage>(deep::flatten(in.image));
    return *in.reference;
}

// max |value(c, x, y) - libdeep| over R, G, B, A and the data window.
template <typename Get>
double maxErrorRgba(Input& in, Get&& value) {
    const deep::FlatImage& ref = reference(in);
    double worst = 0.0;
    const char* names[] = {"R", "G", "B", "A"};
    for (int k = 0; k < 4; ++k) {
        const int c = ref.findChannel(names[k]);
        if (c < 0) continue;
        for (int y = 0; y < ref.height(); ++y)
            for (int x = 0; x < ref.width(); ++x) {
                const double d =
                    std::fabs(double(value(k, x, y)) -
                              double(ref.plane(c)[ref.pixelIndex(ref.dataWindow().min.x + x,
                                                                 ref.dataWindow().min.y + y)]));
                worst = std::max(worst, std::isnan(d) ? 1e30 : d);
            }
    }
    return worst;
}

void samplesCounter(benchmark::State& state, std::size_t samples) {
    state.counters["samples/s"] =
        benchmark::Counter(double(samples), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["samples"] = double(samples);
}

void libdeepFlatten(benchmark::State& state, Input& in, int threads, deep::PixelFilter filter) {
    deep::FlattenOptions o;
    o.threads = threads;
    o.filter = filter;
    for (auto _ : state) benchmark::DoNotOptimize(deep::flatten(in.image, o));
    samplesCounter(state, in.image.sampleCount());
}

void oiioFlatten(benchmark::State& state, Input& in, int threads) {
    const OIIO::ImageBuf& src = oiioDeep(in);
    setPeerThreads(threads);
    OIIO::ImageBuf out;
    for (auto _ : state) {
        out = OIIO::ImageBufAlgo::flatten(src, {}, threads);
        benchmark::DoNotOptimize(out.localpixels());
    }
    setPeerThreads(allThreads());
    const OIIO::ImageSpec& spec = out.spec();
    const char* names[] = {"R", "G", "B", "A"};
    state.counters["max_err"] = maxErrorRgba(in, [&](int k, int x, int y) {
        const int c = spec.channelindex(names[k]);
        return c < 0 ? 0.0f : out.getchannel(spec.x + x, spec.y + y, 0, c);
    });
    samplesCounter(state, in.image.sampleCount());
}

void libdeepReadFlatten(benchmark::State& state, Input& in, int threads) {
    deep::ReadOptions r;
    r.threads = threads;
    deep::FlattenOptions o;
    o.threads = threads;
    for (auto _ : state)
        benchmark::DoNotOptimize(deep::flatten(deep::readDeepImage(in.path, r), o));
    samplesCounter(state, in.image.sampleCount());
}

void libdeepRead(benchmark::State& state, Input& in, int threads) {
    deep::ReadOptions r;
    r.threads = threads;
    for (auto _ : state) benchmark::DoNotOptimize(deep::readDeepImage(in.path, r));
    samplesCounter(state, in.image.sampleCount());
}

void openexrReadFlatten(benchmark::State& state, Input& in, int threads) {
    setPeerThreads(threads);
    std::vector<Imf::Rgba> pixels;
    int width = 0;
    for (auto _ : state) {
        Imf::RgbaInputFile file(in.path.c_str(), threads == 1 ? 0 : threads);
        const Imath::Box2i dw = file.dataWindow();
        width = dw.max.x - dw.min.x + 1;
        pixels.resize(std::size_t(width) * std::size_t(dw.max.y - dw.min.y + 1));
        file.setFrameBuffer(pixels.data() - dw.min.x - std::ptrdiff_t(dw.min.y) * width, 1,
                            std::size_t(width));
        file.readPixels(dw.min.y, dw.max.y);
        benchmark::DoNotOptimize(pixels.data());
    }
    setPeerThreads(allThreads());
    state.counters["max_err"] = maxErrorRgba(in, [&](int k, int x, int y) {
        const Imf::Rgba& p = pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)];
        const half v = k == 0 ? p.r : k == 1 ? p.g : k == 2 ? p.b : p.a;
        return float(v);
    });
    samplesCounter(state, in.image.sampleCount());
}

// --- Accuracy: numeric mode against analytic, and both against a very fine numeric reference ---

constexpr int kAccuracySize = 128; // pixels a side of the accuracy set
constexpr int kReferenceSize = 24; // of the reference subset (N = 4096 is slow)
constexpr int kReferenceSteps = 4096;

struct Errors {
    double maxHard = 0, meanHard = 0, maxMixed = 0, meanMixed = 0;
};

// Per-pixel max |a - b| over RGBA, summarised per subset (even rows hard, odd rows mixed).
Errors compare(const deep::FlatImage& a, const deep::FlatImage& b) {
    Errors e;
    std::size_t hard = 0, mixed = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            double d = 0.0;
            for (int c = 0; c < 4; ++c)
                d = std::max(d, double(std::fabs(a.at(c, x, y) - b.at(c, x, y))));
            if (y % 2 == 0) {
                e.maxHard = std::max(e.maxHard, d);
                e.meanHard += d;
                ++hard;
            } else {
                e.maxMixed = std::max(e.maxMixed, d);
                e.meanMixed += d;
                ++mixed;
            }
        }
    e.meanHard /= double(std::max<std::size_t>(1, hard));
    e.meanMixed /= double(std::max<std::size_t>(1, mixed));
    return e;
}

deep::FlattenOptions accuracyOptions(int steps) {
    deep::FlattenOptions o;
    o.mode = steps ? deep::FlattenMode::Numeric : deep::FlattenMode::Analytic;
    o.steps = std::max(1, steps);
    o.depth = false;
    o.threads = 1;
    return o;
}

struct AccuracyData {
    deep::DeepImage set, small;
    deep::FlatImage analytic, smallAnalytic, smallReference;
};

AccuracyData& accuracyData() {
    static std::unique_ptr<AccuracyData> d;
    if (!d) {
        d = std::make_unique<AccuracyData>();
        d->set = bench::makeAccuracySet(kAccuracySize, kAccuracySize);
        d->small = bench::makeAccuracySet(kReferenceSize, kReferenceSize);
        d->analytic = deep::flatten(d->set, accuracyOptions(0));
        d->smallAnalytic = deep::flatten(d->small, accuracyOptions(0));
        deep::FlattenOptions ref = accuracyOptions(kReferenceSteps);
        ref.threads = 0;
        d->smallReference = deep::flatten(d->small, ref);
    }
    return *d;
}

void setErrors(benchmark::State& state, const std::string& prefix, const Errors& e) {
    state.counters[prefix + "max_hard"] = e.maxHard;
    state.counters[prefix + "mean_hard"] = e.meanHard;
    state.counters[prefix + "max_mixed"] = e.maxMixed;
    state.counters[prefix + "mean_mixed"] = e.meanMixed;
}

void accuracy(benchmark::State& state, int steps) {
    AccuracyData& d = accuracyData();
    const deep::FlattenOptions o = accuracyOptions(steps);
    deep::FlatImage result;
    for (auto _ : state) result = deep::flatten(d.set, o);
    setErrors(state, "", compare(result, d.analytic));
    setErrors(state, "ref_",
              compare(steps ? deep::flatten(d.small, o) : d.smallAnalytic, d.smallReference));
    state.counters["steps"] = steps;
    samplesCounter(state, d.set.sampleCount());
}

void reg(const std::string& name, std::function<void(benchmark::State&)> fn) {
    benchmark::RegisterBenchmark(name.c_str(),
                                 [fn](benchmark::State& s) {
                                     try {
                                         fn(s);
                                     } catch (const std::exception& e) {
                                         s.SkipWithError(e.what());
                                     }
                                 })
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
}

void registerAll() {
    std::vector<int> threadCounts{1};
    if (allThreads() > 1) threadCounts.push_back(allThreads());
    const std::pair<const char*, const char*> files[] = {
        {"LeftView_Trunks", "openexr-images/LeftView_Trunks.exr"},
        {"LowResLeftView_Balls", "openexr-images/LowResLeftView_Balls.exr"},
        {"LowResLeftView_Leaves", "openexr-images/LowResLeftView_Leaves.exr"},
        {"LowResLeftView_Trunks", "openexr-images/LowResLeftView_Trunks.exr"},
        {"sample1", "exrflatten/sample1.exr"},
    };
    for (const auto& [name, rel] : files) {
        const std::string path = (fs::path(DEEP_SHARED_DATA) / rel).string();
        if (!fs::exists(path)) continue;
        const std::string n = name;
        for (int t : threadCounts) {
            const std::string ts = "/t" + std::to_string(t);
            auto in = [n, path]() -> Input& { return fileInput(n, path); };
            reg("flatten/" + n + "/libdeep" + ts,
                [=](auto& s) { libdeepFlatten(s, in(), t, deep::PixelFilter::Box); });
            reg("flatten/" + n + "/oiio" + ts, [=](auto& s) { oiioFlatten(s, in(), t); });
            reg("readflatten/" + n + "/libdeep" + ts,
                [=](auto& s) { libdeepReadFlatten(s, in(), t); });
            reg("read/" + n + "/libdeep" + ts, [=](auto& s) { libdeepRead(s, in(), t); });
            reg("readflatten/" + n + "/openexr" + ts,
                [=](auto& s) { openexrReadFlatten(s, in(), t); });
        }
    }
    for (bench::Scene scene : bench::allScenes()) {
        const std::string n = "gen_" + bench::sceneName(scene);
        // The peers read legacy files only: the two legacy scenes go through a file for them.
        const bool legacy =
            scene == bench::Scene::Legacy || scene == bench::Scene::VolumesOverlapping;
        for (int t : threadCounts) {
            const std::string ts = "/t" + std::to_string(t);
            reg("flatten/" + n + "/libdeep" + ts, [=](auto& s) {
                libdeepFlatten(s, sceneInput(scene, false), t, deep::PixelFilter::Box);
            });
            if (scene == bench::Scene::MaskedNoOverlap)
                reg("flatten/" + n + "/libdeep_gaussian" + ts, [=](auto& s) {
                    libdeepFlatten(s, sceneInput(scene, false), t, deep::PixelFilter::Gaussian);
                });
            if (!legacy) continue;
            reg("flatten/" + n + "/oiio" + ts,
                [=](auto& s) { oiioFlatten(s, sceneInput(scene, true), t); });
            reg("readflatten/" + n + "/libdeep" + ts,
                [=](auto& s) { libdeepReadFlatten(s, sceneInput(scene, true), t); });
            reg("read/" + n + "/libdeep" + ts,
                [=](auto& s) { libdeepRead(s, sceneInput(scene, true), t); });
            reg("readflatten/" + n + "/openexr" + ts,
                [=](auto& s) { openexrReadFlatten(s, sceneInput(scene, true), t); });
        }
    }
    reg("accuracy/analytic", [](auto& s) { accuracy(s, 0); });
    for (int steps : {1, 2, 4, 8, 16, 64})
        reg("accuracy/numeric_N" + std::to_string(steps), [steps](auto& s) { accuracy(s, steps); });
}

} // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    registerAll();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::error_code ec;
    fs::remove_all(fs::path(scratchPath("x")).parent_path(), ec);
    return 0;
}
