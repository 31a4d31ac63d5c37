// The renderer's throughput on the sample scenes beside Embree's own bound on the same rays:
//   EmbreeNearest  primary rays, nearest hit only (rtcIntersect1, no filter): the bound
//   EmbreeAllHits  the same rays collecting every hit (the filter callback the renderer uses)
//   Flat           the conventional render: all hits, shaded, composited per ray
//   DeepRay        deeprender --mode ray: all hits, shaded, accumulated and collapsed
//   DeepReyes      deeprender --mode reyes: split, dice, shade, sample, accumulate, collapse
// Counters: rays/s (or micropolygons/s, hits/s and sampleTests, the micropolygon mode's exact
// tests a frame). Threads: the argument (0 = all cores).
// Scenes: BENCH_RENDER_SCENES=a,b,... (samples/scenes names; default intersection,motion).
#include "camera_model.h"
#include "ray_tracer.h"
#include "render.h"
#include "sample_pattern.h"
#include "scene_json.h"
#include "world_geometry.h"

#include <benchmark/benchmark.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

std::string scenePath(const std::string& name) { return std::string(DEEP_SOURCE_DIR) + "/samples/scenes/" + name + ".json"; }

// Rays of the ray mode's pattern over the frame, traced with `fn(tracer, ray, time)`.
template <class Fn>
std::uint64_t traceFrame(const render::Scene& scene, int threads, Fn&& fn) {
    static thread_local std::vector<render::SurfaceHit> hits;
    const auto geometry = render::buildWorldGeometry(scene);
    const render::RayTracer tracer(geometry);
    const render::CameraModel cam(scene.camera);
    const render::SamplePattern pattern(64, 0, scene.camera.shutterOpen, scene.camera.shutterClose);
    std::atomic<std::uint64_t> found{0};
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, scene.camera.height), [&](const tbb::blocked_range<int>& r) {
            std::uint64_t n = 0;
            for (int y = r.begin(); y != r.end(); ++y)
                for (int x = 0; x < scene.camera.width; ++x)
                    for (int k = 0; k < 64; ++k) {
                        const render::CameraSample s = pattern.sample(x, y, k);
                        const render::Ray ray = cam.ray(s.x, s.y, s.lensX, s.lensY);
                        n += fn(tracer, ray, s.time, hits);
                    }
            found += n;
        });
    });
    return found;
}

void setRays(benchmark::State& state, const render::Scene& scene) {
    const double rays = double(scene.camera.width) * scene.camera.height * 64;
    state.counters["rays/s"] = benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
}

void EmbreeNearest(benchmark::State& state, const std::string& name) {
    const render::Scene scene = render::loadScene(scenePath(name));
    for (auto _ : state)
        benchmark::DoNotOptimize(traceFrame(scene, int(state.range(0)), [&](const render::RayTracer& t, const render::Ray& r, float time, auto&) {
            render::SurfaceHit h;
            return std::uint64_t(t.nearestHit(r.origin, r.direction, float(scene.camera.nearDepth), float(scene.camera.farDepth), time, h));
        }));
    setRays(state, scene);
}

void EmbreeAllHits(benchmark::State& state, const std::string& name) {
    const render::Scene scene = render::loadScene(scenePath(name));
    for (auto _ : state)
        benchmark::DoNotOptimize(traceFrame(scene, int(state.range(0)), [&](const render::RayTracer& t, const render::Ray& r, float time, auto& hits) {
            return std::uint64_t(t.allHits(r.origin, r.direction, float(scene.camera.nearDepth), float(scene.camera.farDepth), time, 256, hits));
        }));
    setRays(state, scene);
}

void Flat(benchmark::State& state, const std::string& name) {
    const render::Scene scene = render::loadScene(scenePath(name));
    render::RenderOptions o;
    o.threads = int(state.range(0));
    for (auto _ : state) benchmark::DoNotOptimize(render::renderFlat(scene, o));
    setRays(state, scene);
}

void Deep(benchmark::State& state, const std::string& name, render::VisibilityMode mode) {
    const render::Scene scene = render::loadScene(scenePath(name));
    render::RenderOptions o;
    o.mode = mode;
    o.threads = int(state.range(0));
    render::RenderStats stats;
    for (auto _ : state) benchmark::DoNotOptimize(render::renderDeep(scene, o, &stats));
    if (mode == render::VisibilityMode::Ray) setRays(state, scene);
    else {
        state.counters["micropolygons/s"] = benchmark::Counter(double(stats.micropolygons), benchmark::Counter::kIsIterationInvariantRate);
        state.counters["sampleTests"] = double(stats.sampleTests); // exact tests a frame
    }
    state.counters["hits/s"] = benchmark::Counter(double(stats.collapse.inputSamples), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["samples"] = double(stats.samples);
}

// Scenes: BENCH_RENDER_SCENES (comma-separated names in samples/scenes), else these two.
std::vector<std::string> benchScenes() {
    const char* env = std::getenv("BENCH_RENDER_SCENES");
    std::string list = env && *env ? env : "intersection,motion";
    std::vector<std::string> names;
    for (std::size_t at = 0; at <= list.size();) {
        const std::size_t comma = std::min(list.find(',', at), list.size());
        if (comma > at) names.push_back(list.substr(at, comma - at));
        at = comma + 1;
    }
    return names;
}

int registerAll() {
    for (const std::string& n : benchScenes()) {
        for (int threads : {1, 0}) {
            benchmark::RegisterBenchmark(("EmbreeNearest/" + n).c_str(), EmbreeNearest, n)->Arg(threads)->UseRealTime()->Unit(benchmark::kMillisecond);
            benchmark::RegisterBenchmark(("EmbreeAllHits/" + n).c_str(), EmbreeAllHits, n)->Arg(threads)->UseRealTime()->Unit(benchmark::kMillisecond);
            benchmark::RegisterBenchmark(("Flat/" + n).c_str(), Flat, n)->Arg(threads)->UseRealTime()->Unit(benchmark::kMillisecond);
            benchmark::RegisterBenchmark(("DeepRay/" + n).c_str(), Deep, n, render::VisibilityMode::Ray)->Arg(threads)->UseRealTime()->Unit(benchmark::kMillisecond);
            benchmark::RegisterBenchmark(("DeepReyes/" + n).c_str(), Deep, n, render::VisibilityMode::Micropolygon)->Arg(threads)->UseRealTime()->Unit(benchmark::kMillisecond);
        }
    }
    return 0;
}
const int registered = registerAll();

} // namespace

BENCHMARK_MAIN();
