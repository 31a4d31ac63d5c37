// HBAO against ray-traced AO, per pixel (what a full-mask deep sample carries: the mean over the
// pixel's texels that see a surface), against two converged references: the unattenuated,
// cosine-weighted visibility the renderer shows (AoQuantity::Visibility) and the attenuated
// obscurance HBAO estimates (AoQuantity::Obscurance, the same W(r) and radius). Each reference is
// the mean of two independent runs; its own noise is reported as mean and p95 of half their
// per-pixel difference. Every method is timed on one thread (CPU s of the AO pass, plus the
// buffer HBAO traces for itself) and on all threads (wall).
// Contact rows: means over the texels within 0.3 of a sphere's lowest point (floor and sphere
// apart) of both references, of the obscurance against the depth buffer alone and of HBAO.
// Not a Google Benchmark: each setting runs once and is timed whole.
//   bench_ao_compare SCENE.json OUT_DIR [--width W] [--reference-rays N]
// Writes OUT_DIR/ao.tsv, OUT_DIR/contact.tsv and OUT_DIR/<setting>.png (per-pixel AO as grey).
#include "camera_model.h"
#include "hbao.h"
#include "ray_tracer.h"
#include "sample_pattern.h"
#include "scene_json.h"
#include "world_geometry.h"

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

struct Frame {
    int width = 0, height = 0;
};

// Per-pixel mean of `ao` over the texels of `b` that see a surface; -1 where none does.
std::vector<double> pixelMeans(const render::SubpixelBuffer& b, const std::vector<float>& ao,
                               const Frame& f) {
    std::vector<double> out(std::size_t(f.width) * std::size_t(f.height), -1.0);
    for (int py = 0; py < f.height; ++py)
        for (int px = 0; px < f.width; ++px) {
            double s = 0;
            int n = 0;
            for (int ty = 0; ty < b.perPixel; ++ty)
                for (int tx = 0; tx < b.perPixel; ++tx) {
                    const std::size_t i = b.index(px * b.perPixel + tx, py * b.perPixel + ty);
                    if (!std::isfinite(b.depth[i])) continue;
                    s += ao[i], ++n;
                }
            if (n) out[std::size_t(py) * std::size_t(f.width) + std::size_t(px)] = s / n;
        }
    return out;
}

struct Stat {
    double mean = 0, p95 = 0;
};

Stat statOf(std::vector<double> e) {
    Stat s;
    if (e.empty()) return s;
    for (double v : e) s.mean += v;
    s.mean /= double(e.size());
    std::sort(e.begin(), e.end());
    s.p95 = e[std::size_t(0.95 * double(e.size() - 1))];
    return s;
}

// |method - reference| over the pixels the reference sees (a method that sees nothing there: 1).
Stat pixelError(const std::vector<double>& method, const std::vector<double>& reference) {
    std::vector<double> e;
    for (std::size_t i = 0; i < reference.size(); ++i) {
        if (reference[i] < 0) continue;
        e.push_back(std::abs((method[i] < 0 ? 1.0 : method[i]) - reference[i]));
    }
    return statOf(e);
}

void writeGrey(const std::string& path, const std::vector<double>& pixels, const Frame& f) {
    std::vector<float> v(pixels.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = pixels[i] < 0 ? 1.0f : float(pixels[i]);
    OIIO::ImageBuf buf(OIIO::ImageSpec(f.width, f.height, 1, OIIO::TypeDesc::FLOAT));
    buf.set_pixels(OIIO::ROI(0, f.width, 0, f.height, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT, v.data());
    buf.write(path);
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(
            stderr,
            "usage: bench_ao_compare SCENE.json OUT_DIR [--width W] [--reference-rays N]\n");
        return 2;
    }
    const std::string out = argv[2];
    int width = 160, referenceRays = 64;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (std::string(argv[i]) == "--width") width = std::atoi(argv[i + 1]);
        if (std::string(argv[i]) == "--reference-rays") referenceRays = std::atoi(argv[i + 1]);
    }
    render::Scene scene = render::loadScene(argv[1]);
    scene.camera.height =
        int(std::lround(double(scene.camera.height) * width / scene.camera.width));
    scene.camera.width = width;
    const Frame frame{scene.camera.width, scene.camera.height};
    const float radius = float(scene.ambientOcclusion.radius);
    const auto geometry = render::buildWorldGeometry(scene);
    const render::RayTracer tracer(geometry);
    const render::CameraModel cam(scene.camera);
    const render::SamplePattern pattern(64, 0, scene.camera.shutterOpen, scene.camera.shutterClose);
    const deep::Box2i window(Imath::V2i(0, 0),
                             Imath::V2i(scene.camera.width - 1, scene.camera.height - 1));

    std::map<int, render::SubpixelBuffer> buffers;
    std::map<int, double> bufferSeconds;
    for (int t : {1, 2, 4, 8}) {
        const double t0 = now();
        buffers[t] = render::buildSubpixelBuffer(tracer, cam, pattern, window, t, 1);
        bufferSeconds[t] = now() - t0;
    }
    const render::SubpixelBuffer& full = buffers[8];

    // References at 8 texels a pixel, each the mean of two seeds; noise = half their difference.
    auto reference = [&](const std::function<std::vector<float>(std::uint32_t)>& run,
                         const std::string& name, Stat& noise, double& seconds) {
        const double t0 = now();
        const std::vector<double> a = pixelMeans(full, run(99), frame),
                                  b = pixelMeans(full, run(199), frame);
        seconds = now() - t0;
        std::vector<double> mean(a.size()), half;
        for (std::size_t i = 0; i < a.size(); ++i) {
            mean[i] = a[i] < 0 ? -1.0 : 0.5 * (a[i] + b[i]);
            if (a[i] >= 0) half.push_back(0.5 * std::abs(a[i] - b[i]));
        }
        noise = statOf(half);
        writeGrey(out + "/" + name + ".png", mean, frame);
        return mean;
    };
    Stat visNoise, obsNoise;
    double visSeconds, obsSeconds;
    const std::vector<double> visRef = reference(
        [&](std::uint32_t s) {
            return render::rayTracedAoBuffer(full, tracer, radius, referenceRays, s, 0,
                                             render::AoQuantity::Visibility);
        },
        "reference_visibility", visNoise, visSeconds);
    const std::vector<double> obsRef = reference(
        [&](std::uint32_t s) {
            return render::rayTracedAoBuffer(full, tracer, radius, referenceRays, s, 0,
                                             render::AoQuantity::Obscurance);
        },
        "reference_obscurance", obsNoise, obsSeconds);
    std::printf(
        "references: %d rays a subpixel texel (%d a pixel) x 2 seeds; visibility %.1f s "
        "(noise mean %.4f p95 %.4f), obscurance %.1f s (noise mean %.4f p95 %.4f); "
        "buffers on one thread: 1 texel a pixel %.3f s, 2x2 %.3f s, 4x4 %.3f s, 8x8 %.3f s\n",
        referenceRays, referenceRays * 64, visSeconds, visNoise.mean, visNoise.p95, obsSeconds,
        obsNoise.mean, obsNoise.p95, bufferSeconds[1], bufferSeconds[2], bufferSeconds[4],
        bufferSeconds[8]);

    std::ofstream tsv(out + "/ao.tsv");
    tsv << "setting\tkind\ttexels\trays_a_pixel\tbuffer_seconds\tcpu_seconds\twall_seconds\tvis_"
           "mean\tvis_p95\tobs_mean\tobs_p95\n";
    std::printf("%-28s %8s %8s %8s %8s %8s %8s %8s\n", "setting", "buf s", "cpu s", "wall s",
                "vis mean", "vis p95", "obs mean", "obs p95");
    auto row = [&](const std::string& name, const std::string& kind, int texels, int raysAPixel,
                   const std::function<std::vector<float>(int threads)>& run, bool image) {
        double t0 = now();
        const std::vector<float> one = run(1);
        const double cpu = now() - t0;
        t0 = now();
        run(0);
        const double wall = now() - t0;
        const std::vector<double> pix = pixelMeans(buffers[texels], one, frame);
        const Stat v = pixelError(pix, visRef), o = pixelError(pix, obsRef);
        const double buf = kind == "hbao" ? bufferSeconds[texels] : 0.0;
        tsv << name << "\t" << kind << "\t" << texels << "\t" << raysAPixel << "\t" << buf << "\t"
            << cpu << "\t" << wall << "\t" << v.mean << "\t" << v.p95 << "\t" << o.mean << "\t"
            << o.p95 << "\n";
        std::printf("%-28s %8.3f %8.3f %8.3f %8.4f %8.4f %8.4f %8.4f\n", name.c_str(), buf, cpu,
                    wall, v.mean, v.p95, o.mean, o.p95);
        if (image) writeGrey(out + "/" + name + ".png", pix, frame);
        return one;
    };
    // Ray-traced AO: `rays` a texel at `texels` a pixel side, both quantities.
    const std::pair<int, int> rayCosts[] = {{1, 1}, {1, 4}, {1, 16}, {2, 1},
                                            {4, 1}, {8, 1}, {8, 4},  {8, 16}};
    for (const auto quantity : {render::AoQuantity::Visibility, render::AoQuantity::Obscurance})
        for (const auto& [texels, rays] : rayCosts) {
            const int perPixel = texels * texels * rays;
            const std::string name =
                std::string(quantity == render::AoQuantity::Visibility ? "ray_vis_" : "ray_obs_") +
                std::to_string(perPixel) + "_a_pixel" +
                (texels > 1 ? "_" + std::to_string(texels) + "x" + std::to_string(texels) : "");
            row(
                name, "ray", texels, perPixel,
                [&, texels = texels, rays = rays](int threads) {
                    return render::rayTracedAoBuffer(buffers[texels], tracer, radius, rays, 7,
                                                     threads, quantity);
                },
                perPixel == 64);
        }
    struct HbaoSetting {
        int texels, ds;
        bool blur;
        float bias;
    };
    const HbaoSetting settings[] = {
        {1, 4, false, 10},  {1, 4, true, 10},  {1, 8, false, 10}, {1, 8, true, 10},
        {1, 16, false, 10}, {1, 16, true, 10}, {1, 8, true, 0},   {2, 4, true, 10},
        {2, 8, false, 10},  {2, 8, true, 10},  {2, 16, true, 10}, {4, 8, true, 10},
        {8, 8, true, 10},
    };
    std::vector<float> hbaoPixel, hbaoPixelNoBias, hbaoSub;
    for (const HbaoSetting& s : settings) {
        render::HbaoOptions o;
        o.directions = o.steps = s.ds;
        o.radius = radius;
        o.blur = s.blur;
        o.angleBiasDegrees = s.bias;
        o.texelsPerPixel = s.texels;
        const std::string name = "hbao_" + std::to_string(s.texels) + "t_" + std::to_string(s.ds) +
                                 "x" + std::to_string(s.ds) + (s.blur ? "_blur" : "") +
                                 (s.bias == 0 ? "_bias0" : "");
        const std::vector<float> ao = row(
            name, "hbao", s.texels, 0,
            [&](int threads) {
                render::HbaoOptions ot = o;
                ot.threads = threads;
                return render::computeHbao(buffers[s.texels], cam, ot);
            },
            true);
        if (s.texels == 1 && s.ds == 8 && s.blur) (s.bias == 0 ? hbaoPixelNoBias : hbaoPixel) = ao;
        if (s.texels == 8) hbaoSub = ao;
    }

    // Contact: hidden geometry against attenuation, on the texels near each sphere's lowest point.
    const int contactRays = 16; // means over thousands of texels: noise well under 0.01
    const std::vector<float> vis = render::rayTracedAoBuffer(full, tracer, radius, contactRays, 5,
                                                             0, render::AoQuantity::Visibility),
                             obs = render::rayTracedAoBuffer(full, tracer, radius, contactRays, 5,
                                                             0, render::AoQuantity::Obscurance),
                             hf = render::heightfieldObscuranceBuffer(full, full, cam, radius,
                                                                      contactRays, 32, 5, 0);
    std::vector<glm::vec3> bottoms;
    for (const render::Object& ob : scene.objects)
        if (ob.shape.kind == render::ShapeKind::Sphere)
            bottoms.push_back(glm::vec3(ob.openTransform[3]) -
                              glm::vec3(0, float(ob.shape.radius), 0));
    std::ofstream ctsv(out + "/contact.tsv");
    ctsv << "region\ttexels\tvisibility\tobscurance\tobscurance_depth_buffer_only\thbao_1t_8x8_"
            "blur\thbao_1t_8x8_blur_bias0\thbao_8t_8x8_blur\n";
    for (int region = 0; region < 2; ++region) {
        double sum[6] = {0, 0, 0, 0, 0, 0};
        int n = 0;
        for (int y = 0; y < full.height; ++y)
            for (int x = 0; x < full.width; ++x) {
                const std::size_t i = full.index(x, y);
                if (!std::isfinite(full.depth[i])) continue;
                const glm::vec3 p = full.position[i];
                const bool floor = full.normal[i].y > 0.999f;
                if (floor != (region == 0)) continue;
                bool near = false;
                for (const glm::vec3& b : bottoms) near = near || glm::length(p - b) < 0.3f;
                if (!near) continue;
                const float rx = (x + 0.5f) / 8.0f, ry = (y + 0.5f) / 8.0f;
                sum[0] += vis[i], sum[1] += obs[i], sum[2] += hf[i];
                sum[3] += render::aoAtRaster(buffers[1], hbaoPixel, rx, ry);
                sum[4] += render::aoAtRaster(buffers[1], hbaoPixelNoBias, rx, ry);
                sum[5] += hbaoSub[i];
                ++n;
            }
        ctsv << (region == 0 ? "floor" : "sphere") << "\t" << n;
        std::printf("contact %-6s (%d texels):", region == 0 ? "floor" : "sphere", n);
        for (double s : sum) {
            ctsv << "\t" << (n ? s / n : 0.0);
            std::printf(" %.4f", n ? s / n : 0.0);
        }
        ctsv << "\n";
        std::printf("\n");
    }
    return 0;
}
