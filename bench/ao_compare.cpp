// HBAO against ray-traced AO on the renderer's own subpixel buffers: error (mean and 95th
// percentile of |HBAO - reference|) and time for each setting, and the AO images for a grid.
// Not a Google Benchmark: each setting runs once (HBAO is deterministic) and is timed whole.
//   bench_ao_compare SCENE.json OUT_DIR [--width W] [--reference-rays N]
// Writes OUT_DIR/ao.tsv and OUT_DIR/<setting>.png (AO as grey, the reference as reference.png).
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
#include <string>
#include <vector>

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

void writeGrey(const std::string& path, const render::SubpixelBuffer& b,
               const std::vector<float>& ao) {
    OIIO::ImageSpec spec(b.width, b.height, 1, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf buf(spec);
    buf.set_pixels(OIIO::ROI(0, b.width, 0, b.height, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT,
                   ao.data());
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
    int width = 160, referenceRays = 256;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (std::string(argv[i]) == "--width") width = std::atoi(argv[i + 1]);
        if (std::string(argv[i]) == "--reference-rays") referenceRays = std::atoi(argv[i + 1]);
    }
    render::Scene scene = render::loadScene(argv[1]);
    scene.camera.height =
        int(std::lround(double(scene.camera.height) * width / scene.camera.width));
    scene.camera.width = width;
    const float radius = float(scene.ambientOcclusion.radius);
    const auto geometry = render::buildWorldGeometry(scene);
    const render::RayTracer tracer(geometry);
    const render::CameraModel cam(scene.camera);
    const render::SamplePattern pattern(64, 0, scene.camera.shutterOpen, scene.camera.shutterClose);
    const deep::Box2i window(Imath::V2i(0, 0),
                             Imath::V2i(scene.camera.width - 1, scene.camera.height - 1));

    double t = now();
    const render::SubpixelBuffer full =
        render::buildSubpixelBuffer(tracer, cam, pattern, window, false, 1);
    const double fullBufferSeconds = now() - t;
    t = now();
    const render::SubpixelBuffer half =
        render::buildSubpixelBuffer(tracer, cam, pattern, window, true, 1);
    const double halfBufferSeconds = now() - t;
    t = now();
    const std::vector<float> reference =
        render::rayTracedAoBuffer(full, tracer, radius, referenceRays, 99, 0);
    const double referenceSeconds = now() - t;
    writeGrey(out + "/reference.png", full, reference);
    // The renderer's own ray-traced AO at its default cost (1 ray a subpixel, 64 a pixel),
    // averaged over each pixel's 64 subpixels as a deep sample would be, is another baseline.
    t = now();
    const std::vector<float> rt1 = render::rayTracedAoBuffer(full, tracer, radius, 1, 7, 1);
    const double rt1Seconds = now() - t;

    std::ofstream tsv(out + "/ao.tsv");
    tsv << "setting\tdirections\tsteps\tblur\thalf\tseconds\tmean_error\tp95_error\tpixel_mean_"
           "error\tpixel_p95_error\n";
    auto errors = [&](const std::vector<float>& ao, const render::SubpixelBuffer& b, double& mean,
                      double& p95, double& pixMean, double& pixP95) {
        std::vector<double> e;
        for (int y = 0; y < full.height; ++y)
            for (int x = 0; x < full.width; ++x) {
                const std::size_t i = full.index(x, y);
                if (!std::isfinite(full.depth[i])) continue;
                const float v = render::aoAtRaster(b, ao, (x + 0.5f) / 8.0f, (y + 0.5f) / 8.0f);
                e.push_back(std::abs(double(v) - reference[i]));
            }
        mean = 0;
        for (double v : e) mean += v;
        mean /= double(std::max<std::size_t>(1, e.size()));
        std::sort(e.begin(), e.end());
        p95 = e.empty() ? 0 : e[std::size_t(0.95 * double(e.size() - 1))];
        // Per pixel (what a full-mask deep sample carries): means over the 64 subpixels.
        std::vector<double> pe;
        for (int py = 0; py < scene.camera.height; ++py)
            for (int px = 0; px < scene.camera.width; ++px) {
                double a = 0, r = 0;
                int n = 0;
                for (int sy = 0; sy < 8; ++sy)
                    for (int sx = 0; sx < 8; ++sx) {
                        const std::size_t i = full.index(px * 8 + sx, py * 8 + sy);
                        if (!std::isfinite(full.depth[i])) continue;
                        a += render::aoAtRaster(b, ao, px + (sx + 0.5f) / 8.0f,
                                                py + (sy + 0.5f) / 8.0f);
                        r += reference[i];
                        ++n;
                    }
                if (n) pe.push_back(std::abs(a - r) / n);
            }
        pixMean = 0;
        for (double v : pe) pixMean += v;
        pixMean /= double(std::max<std::size_t>(1, pe.size()));
        std::sort(pe.begin(), pe.end());
        pixP95 = pe.empty() ? 0 : pe[std::size_t(0.95 * double(pe.size() - 1))];
    };
    double m, p, pm, pp;
    errors(rt1, full, m, p, pm, pp);
    tsv << "ray1\t0\t0\t0\t0\t" << rt1Seconds << "\t" << m << "\t" << p << "\t" << pm << "\t" << pp
        << "\n";
    std::printf(
        "reference: %d rays a subpixel in %.2f s; subpixel buffers: full %.2f s, half %.2f s\n",
        referenceRays, referenceSeconds, fullBufferSeconds, halfBufferSeconds);
    std::printf("%-22s %8s %10s %10s %10s %10s\n", "setting", "seconds", "mean", "p95", "pix mean",
                "pix p95");
    std::printf("%-22s %8.3f %10.4f %10.4f %10.4f %10.4f\n", "ray-traced, 1/subpixel", rt1Seconds,
                m, p, pm, pp);
    for (int half2 = 0; half2 < 2; ++half2)
        for (int ds : {4, 6, 8, 16})
            for (int blur = 0; blur < 2; ++blur) {
                render::HbaoOptions o;
                o.directions = o.steps = ds;
                o.radius = radius;
                o.blur = blur != 0;
                o.halfResolution = half2 != 0;
                o.threads = 1;
                const render::SubpixelBuffer& b = half2 ? half : full;
                t = now();
                const std::vector<float> ao = render::computeHbao(b, cam, o);
                const double secs = now() - t;
                errors(ao, b, m, p, pm, pp);
                const std::string name = "hbao_" + std::to_string(ds) + "x" + std::to_string(ds) +
                                         (blur ? "_blur" : "") + (half2 ? "_half" : "");
                tsv << name << "\t" << ds << "\t" << ds << "\t" << blur << "\t" << half2 << "\t"
                    << secs << "\t" << m << "\t" << p << "\t" << pm << "\t" << pp << "\n";
                std::printf("%-22s %8.3f %10.4f %10.4f %10.4f %10.4f\n", name.c_str(), secs, m, p,
                            pm, pp);
                writeGrey(out + "/" + name + ".png", b, ao);
            }
    return 0;
}
