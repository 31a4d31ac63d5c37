// transform() throughput, one thread (work on the calling thread, so cpu_time holds on a busy
// machine). Names are
//   transform/<input>/<case>
// <input>: balls (LowResLeftView_Balls.exr: legacy point samples, whole-pixel masks) or masked (a
// generated 512 x 512 image, 4 samples a pixel, every mask partial). <case>: integer (translate
// 7,-3), eighth (translate 0.375,0.625: exact mask shifts), fraction (translate 0.3,0.55),
// rotate (10 degrees about the centre), each with the nearest filter, and box_fraction (the
// fractional translation with the box filter, 4 x 4 points a subpixel). Counters: s_per_Msample
// = seconds per million input samples, out_per_in = output samples per input sample.
// docs/transform.md quotes a run of: bench_transform --benchmark_min_time=1
#include <deep/exr_io.h>
#include <deep/transform.h>

#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <string>

namespace {

deep::DeepImage maskedImage() {
    const deep::Box2i window(Imath::V2i(0, 0), Imath::V2i(511, 511));
    deep::DeepImage image(window, {{"R", deep::ChannelType::Half},
                                   {"G", deep::ChannelType::Half},
                                   {"B", deep::ChannelType::Half},
                                   {"A", deep::ChannelType::Half}});
    std::vector<std::uint32_t> counts(image.pixelCount(), 4);
    image.setSampleCounts(counts);
    std::mt19937_64 rng(1);
    for (std::size_t k = 0; k < image.sampleCount(); ++k) {
        // Depths vary from pixel to pixel, as in a render (identical neighbours would be joined).
        image.zFront()[k] = image.zBack()[k] = float(1 + k % 4) + float(rng() % 1024) / 4096.0f;
        // Half-pixel and quarter-pixel rectangles, and scattered bits.
        const deep::Mask shapes[] = {deep::kMaskLeftHalf, deep::kMaskTopHalf, 0x0000FFFF0000FFFFull,
                                     rng()};
        image.masks()[k] = shapes[k % 4];
        image.flags()[k] = deep::kFlagHardSurface;
        for (int c = 0; c < 4; ++c) image.channelData(c)[k] = float(rng() % 256) / 256.0f;
    }
    image.setHasMasks(true);
    return image;
}

const deep::DeepImage& input(const std::string& name) {
    static std::map<std::string, deep::DeepImage> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second;
    deep::DeepImage image = name == "masked"
                                ? maskedImage()
                                : deep::readDeepImage(std::string(DEEP_SHARED_DATA) +
                                                      "/openexr-images/LowResLeftView_Balls.exr");
    return cache.emplace(name, std::move(image)).first->second;
}

void run(benchmark::State& state, const std::string& name, const deep::Affine2D& m,
         deep::TransformFilter filter) {
    const deep::DeepImage& image = input(name);
    deep::TransformOptions o;
    o.filter = filter;
    o.threads = 1;
    std::size_t out = 0;
    for (auto _ : state) {
        const deep::DeepImage result = deep::transform(image, m, o);
        out = result.sampleCount();
        benchmark::DoNotOptimize(out);
    }
    state.counters["s_per_Msample"] =
        benchmark::Counter(double(image.sampleCount()) * 1e-6 * double(state.iterations()),
                           benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    state.counters["out_per_in"] = double(out) / double(image.sampleCount());
}

void registerAll() {
    const deep::TransformFilter nearest = deep::TransformFilter::Nearest,
                                box = deep::TransformFilter::Box;
    for (const std::string name : {"balls", "masked"}) {
        if (name == "balls" && !std::filesystem::exists(std::string(DEEP_SHARED_DATA) +
                                                        "/openexr-images/LowResLeftView_Balls.exr"))
            continue;
        const double cx = name == "balls" ? 512 : 256, cy = name == "balls" ? 288 : 256;
        const struct {
            const char* what;
            deep::Affine2D m;
            deep::TransformFilter filter;
        } cases[] = {{"integer", deep::Affine2D::translate(7, -3), nearest},
                     {"eighth", deep::Affine2D::translate(0.375, 0.625), nearest},
                     {"fraction", deep::Affine2D::translate(0.3, 0.55), nearest},
                     {"rotate", deep::Affine2D::rotate(10, cx, cy), nearest},
                     {"box_fraction", deep::Affine2D::translate(0.3, 0.55), box}};
        for (const auto& c : cases) {
            const deep::Affine2D m = c.m;
            const deep::TransformFilter f = c.filter;
            benchmark::RegisterBenchmark(("transform/" + name + "/" + c.what).c_str(),
                                         [name, m, f](benchmark::State& s) { run(s, name, m, f); })
                ->Unit(benchmark::kMillisecond);
        }
    }
}

} // namespace

int main(int argc, char** argv) {
    registerAll();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
