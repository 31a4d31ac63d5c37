// bench_volume: the volume integrator's error and time for each method on a fog scene
// (samples/scenes/fog_spot.json by default), against a converged reference (ray marching with
// very many steps), over the scene's camera rays (one through each pixel centre).
//
//   bench_volume [--scene S.json] [--resolution WxH] [--reference-steps N] [--csv OUT.csv]
//                [--preview OUT.png] [--min-seconds T] [--rounds R] [--only NAME-PART]
//
// Each configuration integrates every camera ray that meets a medium, on one thread (the
// surface cuts from RayTracer::allHits are found once, outside the timing), in --rounds rounds
// over all configurations, each round repeating a configuration until it has used
// --min-seconds / rounds of the thread's CPU time; the fastest pass is reported (CPU time, not
// wall time, and the fastest pass: the machine may be shared). Errors are on the ray's fog radiance
// (the segments composited as flatten composites them; the transmittance is closed form in every
// method): mean absolute error over rays and channels relative to the reference's mean, RMSE
// likewise, and the largest absolute error relative to the largest reference value.
// bench/run_volume.sh runs it and plots.
#include "camera_model.h"
#include "lights.h"
#include "ray_tracer.h"
#include "scene_json.h"
#include "shading.h"
#include "volume.h"
#include "world_geometry.h"

#include <deep/error.h>

#include <OpenImageIO/imageio.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// This thread's CPU time: the machine is shared, so wall time would count other processes.
double threadSeconds() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

glm::dvec3 vec3Of(const Json& j) {
    if (j.is_number()) return glm::dvec3(j.get<double>());
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

// The scene's "media" when the scene parser does not read them yet: the fields of docs/volumes.md
// (a transform as for objects: scale, then rotations about X, Y, Z in degrees, then translation).
std::vector<render::Medium> parseMedia(const Json& list) {
    std::vector<render::Medium> out;
    for (const Json& j : list) {
        render::Medium m;
        m.name = j.value("name", "");
        const std::string type = j.value("type", "box");
        if (type != "box" && type != "sphere")
            throw deep::Error("media: type must be box or sphere");
        m.shape = type == "box" ? render::ShapeKind::Box : render::ShapeKind::Sphere;
        if (j.contains("size")) m.size = vec3Of(j["size"]);
        if (j.contains("radius")) m.radius = j["radius"].get<double>();
        if (j.contains("transform")) {
            const Json& t = j["transform"];
            glm::dmat4 x(1.0);
            if (t.contains("translate")) x = glm::translate(x, vec3Of(t["translate"]));
            if (t.contains("rotate")) {
                const glm::dvec3 r = glm::radians(vec3Of(t["rotate"]));
                x = glm::rotate(x, r.z, glm::dvec3(0, 0, 1));
                x = glm::rotate(x, r.y, glm::dvec3(0, 1, 0));
                x = glm::rotate(x, r.x, glm::dvec3(1, 0, 0));
            }
            if (t.contains("scale")) x = glm::scale(x, vec3Of(t["scale"]));
            m.transform = x;
        }
        if (j.contains("scattering")) m.scattering = vec3Of(j["scattering"]);
        if (j.contains("absorption")) m.absorption = vec3Of(j["absorption"]);
        m.g = j.value("g", 0.0);
        m.id = j.value("id", 0u);
        out.push_back(m);
    }
    return out;
}

render::Scene loadFogScene(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw deep::Error(path + ": cannot open");
    std::stringstream ss;
    ss << in.rdbuf();
    Json j = Json::parse(ss.str());
    try {
        render::Scene s = render::parseScene(ss.str(), path);
        if (!s.media.empty() || !j.contains("media")) return s;
    } catch (const deep::Error&) {
        if (!j.contains("media")) throw;
    }
    const std::vector<render::Medium> media = parseMedia(j["media"]);
    j.erase("media");
    render::Scene s = render::parseScene(j.dump(), path);
    s.media = media;
    return s;
}

struct CameraRay {
    glm::vec3 origin, direction;
    std::vector<float> cuts;
    int x, y;
};

struct Config {
    std::string name;
    render::VolumeOptions options;
};

struct Result {
    double seconds = 0;                                   // per pass over the rays
    double shadowRays = 0, evaluations = 0, segments = 0; // per ray
    std::vector<glm::dvec3> color;
};

glm::dvec3 fogColor(const std::vector<render::VolumeSegment>& segs) {
    glm::dvec3 c(0);
    double t = 1;
    for (const auto& s : segs) c += t * glm::dvec3(s.color), t *= 1.0 - s.alpha;
    return c;
}

Result measure(const render::VolumeIntegrator& vi, const std::vector<CameraRay>& rays, float tNear,
               float tFar, double minSeconds) {
    Result r;
    r.color.resize(rays.size());
    std::vector<render::VolumeSegment> segs;
    render::VolumeStats stats;
    std::size_t segments = 0;
    int passes = 0;
    const double start = threadSeconds();
    double best = HUGE_VAL;
    do {
        const double passStart = threadSeconds();
        for (std::size_t i = 0; i < rays.size(); ++i) {
            vi.integrate(rays[i].origin, rays[i].direction, tNear, tFar, 0.0f, rays[i].cuts, segs,
                         passes == 0 ? &stats : nullptr);
            if (passes == 0) r.color[i] = fogColor(segs), segments += segs.size();
        }
        ++passes;
        best = std::min(best, threadSeconds() - passStart);
    } while (threadSeconds() - start < minSeconds);
    r.seconds = best; // the fastest pass: the least disturbed by other work on the machine
    r.shadowRays = double(stats.shadowRays) / rays.size();
    r.evaluations = double(stats.sourceEvaluations) / rays.size();
    r.segments = double(segments) / rays.size();
    return r;
}

struct Errors {
    double mae, rmse, max;
};

Errors errors(const Result& r, const Result& ref) {
    double sum = 0, sq = 0, refSum = 0, refMax = 0, worst = 0;
    for (std::size_t i = 0; i < ref.color.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const double d = std::abs(r.color[i][k] - ref.color[i][k]);
            sum += d, sq += d * d, refSum += ref.color[i][k];
            refMax = std::max(refMax, ref.color[i][k]), worst = std::max(worst, d);
        }
    const double n = 3.0 * ref.color.size(), mean = refSum / n;
    return {sum / n / mean, std::sqrt(sq / n) / mean, worst / refMax};
}

// The frame as the renderer would flatten it: surfaces shaded, fog segments between them.
void writePreview(const std::string& path, const render::Scene& scene,
                  const render::RayTracer& tracer, const render::VolumeIntegrator& vi) {
    const render::Shader shader(scene, render::AovSet{}, &tracer);
    const render::CameraModel cam(scene.camera);
    const int w = scene.camera.width, h = scene.camera.height;
    std::vector<unsigned char> pixels(std::size_t(w) * h * 3);
    tbb::parallel_for(0, h, [&](int y) {
        std::vector<render::SurfaceHit> hits;
        std::vector<float> cuts;
        std::vector<render::VolumeSegment> segs;
        for (int x = 0; x < w; ++x) {
            const render::Ray ray = cam.ray(x + 0.5f, y + 0.5f, 0, 0);
            tracer.allHits(ray.origin, ray.direction, float(scene.camera.nearDepth),
                           float(scene.camera.farDepth), 0, 256, hits);
            cuts.clear();
            for (const auto& hit : hits) cuts.push_back(hit.t);
            vi.integrate(ray.origin, ray.direction, float(scene.camera.nearDepth),
                         float(scene.camera.farDepth), 0, cuts, segs);
            glm::dvec3 c(0);
            double t = 1;
            std::size_t s = 0;
            glm::vec3 behind(1);
            for (const auto& hit : hits) {
                for (; s < segs.size() && segs[s].tBack <= hit.t; ++s)
                    c += t * glm::dvec3(segs[s].color), t *= 1 - segs[s].alpha,
                        behind = segs[s].behind;
                float v[3];
                const render::ShadingPoint sp{ray.origin + ray.direction * hit.t, hit.normal,
                                              -glm::normalize(ray.direction), hit.object};
                const float a = shader.shade(sp, v);
                c += t * glm::dvec3(v[0], v[1], v[2]) * glm::dvec3(behind);
                t *= 1 - a;
            }
            for (; s < segs.size(); ++s) c += t * glm::dvec3(segs[s].color), t *= 1 - segs[s].alpha;
            for (int k = 0; k < 3; ++k)
                pixels[(std::size_t(y) * w + x) * 3 + k] =
                    (unsigned char)std::lround(255 * std::pow(std::clamp(c[k], 0.0, 1.0), 1 / 2.2));
        }
    });
    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->open(path, OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8)) ||
        !out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) || !out->close())
        throw deep::Error(path + ": cannot write the preview");
}

int run(int argc, char** argv) {
    std::string scenePath = std::string(DEEP_SOURCE_DIR) + "/samples/scenes/fog_spot.json";
    std::string csvPath, previewPath;
    int width = 160, height = 90, referenceSteps = 20000;
    double minSeconds = 0.5;
    int rounds = 3;
    std::string only;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw deep::Error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--scene")
            scenePath = next();
        else if (a == "--resolution") {
            if (std::sscanf(next().c_str(), "%dx%d", &width, &height) != 2 || width < 1 ||
                height < 1)
                throw deep::Error("--resolution expects WxH");
        } else if (a == "--reference-steps")
            referenceSteps = std::stoi(next());
        else if (a == "--csv")
            csvPath = next();
        else if (a == "--preview")
            previewPath = next();
        else if (a == "--min-seconds")
            minSeconds = std::stod(next());
        else if (a == "--only")
            only = next();
        else
            throw deep::Error("unknown argument " + a);
    }
    render::Scene scene = loadFogScene(scenePath);
    if (scene.media.empty()) throw deep::Error(scenePath + ": no media");
    const std::vector<render::ObjectGeometry> geometry = render::buildWorldGeometry(scene);
    const render::RayTracer tracer(geometry);
    const render::LightSet lights(scene);
    const float tNear = float(scene.camera.nearDepth), tFar = float(scene.camera.farDepth);

    if (!previewPath.empty()) {
        render::VolumeOptions o;
        writePreview(previewPath, scene, tracer,
                     render::VolumeIntegrator(scene, lights, tracer, o));
        std::fprintf(stderr, "wrote %s\n", previewPath.c_str());
    }

    // Camera rays through the pixel centres of a frame at the benchmark's resolution.
    scene.camera.width = width, scene.camera.height = height;
    const render::CameraModel cam(scene.camera);
    std::vector<CameraRay> rays;
    {
        render::VolumeOptions probe;
        probe.method = render::VolumeMethod::RayMarch;
        probe.steps = 1;
        const render::VolumeIntegrator vi(scene, lights, tracer, probe);
        std::vector<render::SurfaceHit> hits;
        std::vector<render::VolumeSegment> segs;
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const render::Ray r = cam.ray(x + 0.5f, y + 0.5f, 0, 0);
                CameraRay cr{r.origin, r.direction, {}, x, y};
                tracer.allHits(r.origin, r.direction, tNear, tFar, 0, 256, hits);
                for (const auto& h : hits) cr.cuts.push_back(h.t);
                vi.integrate(cr.origin, cr.direction, tNear, tFar, 0, cr.cuts, segs);
                if (!segs.empty()) rays.push_back(std::move(cr));
            }
    }

    // The reference, on every core.
    Result ref;
    {
        render::VolumeOptions o;
        o.method = render::VolumeMethod::RayMarch;
        o.steps = referenceSteps;
        const render::VolumeIntegrator vi(scene, lights, tracer, o);
        ref.color.resize(rays.size());
        const auto start = Clock::now();
        tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
            std::vector<render::VolumeSegment> segs;
            vi.integrate(rays[i].origin, rays[i].direction, tNear, tFar, 0, rays[i].cuts, segs);
            ref.color[i] = fogColor(segs);
        });
        ref.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    }
    // A second reference from the other side: the analytic method at a high quadrature order.
    Result refAnalytic;
    {
        render::VolumeOptions o;
        o.method = render::VolumeMethod::Analytic;
        o.quadratureOrder = 32;
        refAnalytic =
            measure(render::VolumeIntegrator(scene, lights, tracer, o), rays, tNear, tFar, 0);
    }
    const Errors between = errors(refAnalytic, ref);
    std::printf("scene %s, %d x %d camera rays, %zu through the fog; reference: ray marching, %d "
                "steps (%.1f s on all cores)\n\n",
                scenePath.c_str(), width, height, rays.size(), referenceSteps, ref.seconds);
    std::printf("the two references (marching, %d steps; analytic, Gauss-Legendre 32) differ by "
                "rel. MAE %.2e, RMSE %.2e, max %.2e\n\n",
                referenceSteps, between.mae, between.rmse, between.max);

    std::vector<Config> configs;
    for (int n : {10, 50, 100, 300, 800, 2000, 5000, 10000}) {
        Config c{"march " + std::to_string(n), {}};
        c.options.method = render::VolumeMethod::RayMarch, c.options.steps = n;
        configs.push_back(c);
    }
    for (int n : {10, 20, 50, 100, 300, 800, 2000}) {
        Config c{"hybrid " + std::to_string(n), {}};
        c.options.method = render::VolumeMethod::Hybrid, c.options.steps = n;
        configs.push_back(c);
    }
    for (int order : {1, 2, 4, 8, 16}) {
        Config c{"analytic GL " + std::to_string(order), {}};
        c.options.method = render::VolumeMethod::Analytic, c.options.quadratureOrder = order;
        configs.push_back(c);
    }

    std::FILE* csv = csvPath.empty() ? nullptr : std::fopen(csvPath.c_str(), "w");
    if (!csvPath.empty() && !csv) throw deep::Error(csvPath + ": cannot write");
    if (csv)
        std::fprintf(csv, "name,method,steps,coarse,order,ms,mae,rmse,max,mae_analytic,shadow_rays,"
                          "evaluations,segments\n");
    std::printf(
        "| method | time (ms, 1 thread) | rel. MAE | rel. RMSE | max | rel. MAE vs analytic "
        "GL 32 | shadow rays / ray | source evals / ray | segments / ray |\n"
        "|---|---|---|---|---|---|---|---|---|\n");
    if (csv)
        std::fprintf(csv, "\"references\",references,%d,0,32,0,%.6e,%.6e,%.6e,0,0,0,0\n",
                     referenceSteps, between.mae, between.rmse, between.max);
    // Rounds over every configuration, keeping each one's fastest pass: a burst of other work
    // on the machine then spoils one round of a configuration, not its result.
    std::vector<const Config*> chosen;
    for (const Config& c : configs)
        if (only.empty() || c.name.find(only) != std::string::npos) chosen.push_back(&c);
    std::vector<Result> results(chosen.size());
    for (int round = 0; round < rounds; ++round)
        for (std::size_t k = 0; k < chosen.size(); ++k) {
            const render::VolumeIntegrator vi(scene, lights, tracer, chosen[k]->options);
            Result r = measure(vi, rays, tNear, tFar, minSeconds / rounds);
            if (round == 0)
                results[k] = std::move(r);
            else
                results[k].seconds = std::min(results[k].seconds, r.seconds);
        }
    for (std::size_t k = 0; k < chosen.size(); ++k) {
        const Config& c = *chosen[k];
        const Result& r = results[k];
        const Errors e = errors(r, ref), ea = errors(r, refAnalytic);
        std::printf("| %s | %.1f | %.2e | %.2e | %.2e | %.2e | %.1f | %.1f | %.2f |\n",
                    c.name.c_str(), r.seconds * 1e3, e.mae, e.rmse, e.max, ea.mae, r.shadowRays,
                    r.evaluations, r.segments);
        if (csv) {
            const char* m = c.options.method == render::VolumeMethod::RayMarch ? "march"
                            : c.options.method == render::VolumeMethod::Hybrid ? "hybrid"
                                                                               : "analytic";
            std::fprintf(csv, "\"%s\",%s,%d,%d,%d,%.4f,%.6e,%.6e,%.6e,%.6e,%.3f,%.3f,%.3f\n",
                         c.name.c_str(), m, c.options.steps, c.options.coarseSteps,
                         c.options.quadratureOrder, r.seconds * 1e3, e.mae, e.rmse, e.max, ea.mae,
                         r.shadowRays, r.evaluations, r.segments);
        }
    }
    if (csv) std::fclose(csv);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_volume: %s\n", e.what());
        return 1;
    }
}
