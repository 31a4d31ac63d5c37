// bench_defocus: the deep defocus against the renderer's own thin-lens render (ground truth) and
// against a 2D depth-sliced defocus of the flattened image, per quality level: error over the
// frame and on the foreground's edge, time, output samples. One JSON line per method on stdout;
// side-by-side PNGs with --png-dir. bench/run_defocus.sh drives it and writes docs/defocus.md.
//
//   bench_defocus --label far --scene LENS.json --pinhole PIN.exr --truth T.exr [--truth2 T2.exr]
//                 [--pinhole-truth PT.exr]
//                 [--truth-scale 4] [--fg-depth 3] [--band edge|fog] [--threads 1]
//                 [--png-dir DIR] [--crop X,Y,W,H]
// --band fog: the second region is the fog band (pixels where the input's volume samples give at
// least half the flattened luminance) instead of the foreground's edge; images with thick volume
// samples also get a run without volume slices.
#include "defocus_baseline.h"

#include "camera_model.h"
#include "flat_input.h"
#include "flat_output.h"
#include "scene_json.h"

#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flags.h>
#include <deep/flatten.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace {

struct Args {
    std::string label, scene, pinhole, truth, truth2, pinholeTruth, pngDir, band = "edge";
    int truthScale = 4, threads = 1;
    double fgDepth = 3.0;
    int crop[4] = {0, 0, 0, 0};
    std::string renderFlags; // how the input was rendered (written into every row)
    bool shortRuns = false;  // --runs short: quality 8 and, with thick volumes, unsliced only
};

double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// R, G, B, A of `f` averaged over scale x scale blocks (the box filter at the coarser pixel).
deep::FlatImage downsample(const deep::FlatImage& f, int scale) {
    const int w = f.width() / scale, h = f.height() / scale;
    const deep::Box2i box(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1));
    deep::FlatImage out(box, box, {"R", "G", "B", "A"});
    for (int c = 0; c < 4; ++c) {
        const int src = f.findChannel(std::string(1, "RGBA"[c]));
        if (src < 0)
            throw deep::Error("the truth image has no channel " + std::string(1, "RGBA"[c]));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0;
                for (int j = 0; j < scale; ++j)
                    for (int i = 0; i < scale; ++i)
                        s += f.plane(src)[std::size_t(y * scale + j) * std::size_t(f.width()) +
                                          std::size_t(x * scale + i)];
                out.plane(c)[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
                    float(s / (scale * scale));
            }
    }
    return out;
}

struct Errors {
    double mean = 0, max = 0, edgeMean = 0, edgeMax = 0, allMean = 0;
};

// Mean over pixels of the mean |difference| of R, G, B, A; max over pixels and channels. The
// frame excludes a border band (what lies beyond the border is not in the input); the edge is
// the band around the foreground's silhouette inside the frame.
Errors compare(const deep::FlatImage& a, const deep::FlatImage& b, const std::vector<char>& frame,
               const std::vector<char>& edge) {
    Errors e;
    std::size_t nf = 0, ne = 0;
    for (std::size_t p = 0; p < a.pixelCount(); ++p) {
        double sum = 0, mx = 0;
        for (int c = 0; c < 4; ++c) {
            const double d = std::abs(double(a.plane(a.findChannel(std::string(1, "RGBA"[c])))[p]) -
                                      double(b.plane(b.findChannel(std::string(1, "RGBA"[c])))[p]));
            sum += d / 4;
            mx = std::max(mx, d);
        }
        e.allMean += sum;
        if (frame[p]) {
            e.mean += sum;
            e.max = std::max(e.max, mx);
            ++nf;
        }
        if (edge[p]) {
            e.edgeMean += sum;
            e.edgeMax = std::max(e.edgeMax, mx);
            ++ne;
        }
    }
    e.allMean /= double(a.pixelCount());
    e.mean /= double(std::max<std::size_t>(nf, 1));
    e.edgeMean /= double(std::max<std::size_t>(ne, 1));
    return e;
}

deep::FlatImage rgba(const deep::FlatImage& f) {
    deep::FlatImage out(f.dataWindow(), f.displayWindow(), {"R", "G", "B", "A"});
    for (int c = 0; c < 4; ++c) {
        const int src = f.findChannel(std::string(1, "RGBA"[c]));
        std::copy(f.plane(src), f.plane(src) + f.pixelCount(), out.plane(c));
    }
    return out;
}

// Panels in a grid, RGB only (the scenes are opaque), 4 px apart on grey.
void writeMosaic(const std::string& path,
                 const std::vector<std::vector<const deep::FlatImage*>>& rows, int zoom = 1,
                 const int* crop = nullptr) {
    const int pw = (crop ? crop[2] : rows[0][0]->width()) * zoom,
              ph = (crop ? crop[3] : rows[0][0]->height()) * zoom;
    const int gap = 4;
    int cols = 0;
    for (const auto& r : rows) cols = std::max(cols, int(r.size()));
    const int W = cols * pw + (cols - 1) * gap,
              H = int(rows.size()) * ph + (int(rows.size()) - 1) * gap;
    const deep::Box2i box(Imath::V2i(0, 0), Imath::V2i(W - 1, H - 1));
    deep::FlatImage m(box, box, {"R", "G", "B"});
    for (int c = 0; c < 3; ++c) std::fill(m.plane(c), m.plane(c) + m.pixelCount(), 0.18f);
    for (std::size_t r = 0; r < rows.size(); ++r)
        for (std::size_t k = 0; k < rows[r].size(); ++k) {
            const deep::FlatImage& f = *rows[r][k];
            for (int y = 0; y < ph; ++y)
                for (int x = 0; x < pw; ++x) {
                    const int sx = (crop ? crop[0] : 0) + x / zoom,
                              sy = (crop ? crop[1] : 0) + y / zoom;
                    for (int c = 0; c < 3; ++c)
                        m.at(c, int(k) * (pw + gap) + x, int(r) * (ph + gap) + y) =
                            f.at(f.findChannel(std::string(1, "RGB"[c])), sx, sy);
                }
        }
    deeptools::writeFlatImage(path, m);
}

deep::FlatImage errorImage(const deep::FlatImage& a, const deep::FlatImage& b, float gain) {
    deep::FlatImage out(a.dataWindow(), a.displayWindow(), {"R", "G", "B", "A"});
    for (int c = 0; c < 4; ++c) {
        const std::string name(1, "RGBA"[c]);
        const float* pa = a.plane(a.findChannel(name));
        const float* pb = b.plane(b.findChannel(name));
        for (std::size_t p = 0; p < a.pixelCount(); ++p)
            out.plane(c)[p] = c == 3 ? 1.0f : gain * std::abs(pa[p] - pb[p]);
    }
    return out;
}

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string k = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) throw deep::Error(k + ": missing value");
            return argv[++i];
        };
        if (k == "--label")
            a.label = next();
        else if (k == "--scene")
            a.scene = next();
        else if (k == "--pinhole")
            a.pinhole = next();
        else if (k == "--truth")
            a.truth = next();
        else if (k == "--truth2")
            a.truth2 = next();
        else if (k == "--pinhole-truth")
            a.pinholeTruth = next();
        else if (k == "--truth-scale")
            a.truthScale = std::stoi(next());
        else if (k == "--fg-depth")
            a.fgDepth = std::stod(next());
        else if (k == "--threads")
            a.threads = std::stoi(next());
        else if (k == "--band") {
            a.band = next();
            if (a.band != "edge" && a.band != "fog") throw deep::Error("--band: edge or fog");
        } else if (k == "--png-dir")
            a.pngDir = next();
        else if (k == "--crop") {
            if (std::sscanf(next().c_str(), "%d,%d,%d,%d", &a.crop[0], &a.crop[1], &a.crop[2],
                            &a.crop[3]) != 4)
                throw deep::Error("--crop: expected X,Y,W,H");
        } else if (k == "--render-flags") {
            a.renderFlags = next();
        } else if (k == "--runs") {
            const std::string v = next();
            if (v != "all" && v != "short") throw deep::Error("--runs: all or short");
            a.shortRuns = v == "short";
        } else
            throw deep::Error("unknown argument " + k);
    }
    if (a.scene.empty() || a.pinhole.empty() || a.truth.empty())
        throw deep::Error("need --scene, --pinhole, --truth");
    return a;
}

} // namespace

int main(int argc, char** argv) try {
    const Args args = parse(argc, argv);
    // The lens scene's camera, as the renderer builds it, and the same camera in the library's
    // terms.
    const render::Scene scene = render::loadScene(args.scene);
    const render::Camera& rc = scene.camera;
    const render::CameraModel model(rc);
    deep::DefocusCamera cam;
    cam.focalLengthMm = rc.focalLengthMm;
    cam.filmbackWidthMm = 2.0 * rc.focalLengthMm * std::tan(rc.horizontalFovDegrees * M_PI / 360.0);
    cam.fStop = rc.focalLengthMm * 1e-3 / (2.0 * rc.apertureRadius);
    cam.focusDistance = rc.focusDepth;
    cam.imageWidthPx = rc.width;

    const deep::DeepImage pin = deep::readDeepImage(args.pinhole);
    // The library's circle of confusion against the renderer's at every depth of the input.
    // (The renderer computes in float: compared relatively where the CoC is over 0.01 pixel.)
    double cocDiff = 0, cocAbs = 0, maxCoc = 0;
    for (std::size_t s = 0; s < pin.sampleCount(); ++s) {
        const float z = pin.zFront()[s];
        const double mine = cam.cocRadiusPixels(z), theirs = model.confusionRadiusPixels(z);
        cocAbs = std::max(cocAbs, std::abs(mine - theirs));
        if (theirs > 0.01) cocDiff = std::max(cocDiff, std::abs(mine - theirs) / theirs);
        maxCoc = std::max(maxCoc, mine);
    }
    const deep::FlatImage truth = downsample(deeptools::readFlatImage(args.truth), args.truthScale);
    deep::FlattenOptions fo;
    fo.threads = args.threads;
    const deep::FlatImage pinFlat = deep::flatten(pin, fo); // R, G, B, A, Z
    const int w = pin.width(), h = pin.height();
    if (truth.width() != w || truth.height() != h)
        throw deep::Error("truth and pinhole sizes differ");

    // Regions: the frame without a border band of the largest CoC, the foreground edge band.
    const int band = int(std::ceil(maxCoc)) + 1;
    std::vector<char> frame(pin.pixelCount(), 0), edge(pin.pixelCount(), 0),
        fg(pin.pixelCount(), 0);
    const int zc = pinFlat.findChannel("Z");
    for (std::size_t p = 0; p < pin.pixelCount(); ++p) fg[p] = pinFlat.plane(zc)[p] < args.fgDepth;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
            frame[p] = x >= band && y >= band && x < w - band && y < h - band;
            bool near = false;
            for (int dy = -band; dy <= band && !near; ++dy)
                for (int dx = -band; dx <= band && !near; ++dx) {
                    const int sx = x + dx, sy = y + dy;
                    if (sx < 0 || sy < 0 || sx >= w || sy >= h || dx * dx + dy * dy > band * band)
                        continue;
                    near = fg[std::size_t(sy) * std::size_t(w) + std::size_t(sx)] != fg[p];
                }
            edge[p] = near && frame[p];
        }
    bool thickVolumes = false;
    for (std::size_t s = 0; s < pin.sampleCount() && !thickVolumes; ++s)
        thickVolumes = !deep::isHardSurface(pin.flags()[s]) && pin.zBack()[s] > pin.zFront()[s];
    // Pairs of volume samples of one pixel that overlap in depth (not only touch) with masks that
    // overlap but differ: the case where pieces of one slice add up although they should
    // composite (docs/defocus.md, "Volumes").
    std::size_t mixedPairs = 0;
    for (std::size_t p = 0; p < pin.pixelCount(); ++p) {
        const deep::SampleRange r = pin.samples(p);
        for (std::size_t a = r.begin; a < r.end(); ++a)
            for (std::size_t b = a + 1; b < r.end(); ++b) {
                if (deep::isHardSurface(pin.flags()[a]) || deep::isHardSurface(pin.flags()[b]))
                    continue;
                const deep::Mask ma = deep::effectiveMask(pin.masks()[a]),
                                 mb = deep::effectiveMask(pin.masks()[b]);
                const bool depthOverlap =
                    pin.zFront()[a] < pin.zBack()[b] && pin.zFront()[b] < pin.zBack()[a];
                mixedPairs += depthOverlap && (ma & mb) && ma != mb;
            }
    }
    if (args.band == "fog") {
        // The fog's share of each pixel: the input flattened with the colour of everything but
        // its volume samples set to 0 (what is in front still hides the fog behind it).
        deep::DeepImage fogOnly = pin;
        for (int c = 0; c < fogOnly.channelCount(); ++c) {
            if (fogOnly.channels()[std::size_t(c)].role != deep::ChannelRole::Color) continue;
            float* v = fogOnly.channelData(c);
            for (std::size_t s = 0; s < fogOnly.sampleCount(); ++s)
                if (deep::isHardSurface(fogOnly.flags()[s])) v[s] = 0.0f;
        }
        const deep::FlatImage fogFlat = deep::flatten(fogOnly, fo);
        auto lum = [](const deep::FlatImage& f, std::size_t p) {
            return 0.2126 * f.plane(f.findChannel("R"))[p] +
                   0.7152 * f.plane(f.findChannel("G"))[p] +
                   0.0722 * f.plane(f.findChannel("B"))[p];
        };
        for (std::size_t p = 0; p < pin.pixelCount(); ++p)
            edge[p] = frame[p] && lum(fogFlat, p) >= 0.5 * lum(pinFlat, p) && lum(pinFlat, p) > 0;
    }

    std::size_t bandPixels = 0;
    for (char e : edge) bandPixels += e != 0;
    auto report = [&](const std::string& method, const std::string& extra,
                      const deep::FlatImage& out, double wall, double cpu, long long samples) {
        const Errors e = compare(out, truth, frame, edge);
        std::printf(
            "{\"label\": \"%s\", \"method\": \"%s\"%s, \"mean\": %.6g, \"max\": %.6g, "
            "\"edge_mean\": %.6g, "
            "\"edge_max\": %.6g, \"all_mean\": %.6g, \"seconds\": %.4f, \"cpu_seconds\": %.4f, "
            "\"samples\": %lld, \"threads\": %d, \"width\": %d, \"height\": %d, \"max_coc\": %.4f, "
            "\"band\": %d, \"coc_max_rel_diff\": %.3g, \"coc_max_abs_diff\": %.3g, "
            "\"input_samples\": %zu, \"band_pixels\": %zu, \"band_kind\": \"%s\", "
            "\"mixed_mask_pairs\": %zu, \"render_flags\": \"%s\"}\n",
            args.label.c_str(), method.c_str(), extra.c_str(), e.mean, e.max, e.edgeMean, e.edgeMax,
            e.allMean, wall, cpu, samples, args.threads, w, h, maxCoc, band, cocDiff, cocAbs,
            pin.sampleCount(), bandPixels, args.band.c_str(), mixedPairs, args.renderFlags.c_str());
        std::fflush(stdout);
    };
    auto timed = [&](const std::function<deep::FlatImage()>& f, double& wall, double& cpu) {
        const double c0 = cpuSeconds();
        const auto t0 = std::chrono::steady_clock::now();
        deep::FlatImage r = f();
        wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        cpu = cpuSeconds() - c0;
        return r;
    };

    report("pinhole", "", rgba(pinFlat), 0, 0, (long long)pin.sampleCount());
    if (!args.truth2.empty())
        report("truth-noise", "",
               downsample(deeptools::readFlatImage(args.truth2), args.truthScale), 0, 0, 0);
    if (!args.pinholeTruth.empty()) {
        // How well the input itself matches a fine render of the pinhole view (its sampling floor).
        const deep::FlatImage pt =
            downsample(deeptools::readFlatImage(args.pinholeTruth), args.truthScale);
        const Errors e = compare(rgba(pinFlat), pt, frame, edge);
        std::printf(
            "{\"label\": \"%s\", \"method\": \"input-floor\", \"mean\": %.6g, \"max\": %.6g, "
            "\"edge_mean\": %.6g, \"edge_max\": %.6g, \"all_mean\": %.6g, \"truth_scale\": %d}\n",
            args.label.c_str(), e.mean, e.max, e.edgeMean, e.edgeMax, e.allMean, args.truthScale);
    }

    double wall = 0, cpu = 0;
    bench::SlicedDefocusOptions so;
    so.threads = args.threads;
    // The baseline starts from the flattened image: flattening is part of its cost.
    const deep::FlatImage sliced =
        timed([&] { return bench::slicedDefocus(deep::flatten(pin, fo), cam, so); }, wall, cpu);
    report("sliced-2d", "", sliced, wall, cpu, 0);
    so.normalise = true;
    const deep::FlatImage slicedN =
        timed([&] { return bench::slicedDefocus(deep::flatten(pin, fo), cam, so); }, wall, cpu);
    report("sliced-2d-normalised", "", slicedN, wall, cpu, 0);

    struct Run {
        std::string method;
        deep::DefocusOptions o;
        std::string extra;
    };
    std::vector<Run> runs;
    auto base = [&] {
        deep::DefocusOptions o;
        o.threads = args.threads;
        return o;
    };
    {
        Run r{"deep-gather", base(), ""};
        r.o.method = deep::DefocusMethod::Gather;
        runs.push_back(r);
    }
    for (int q : {1, 2, 4, 8}) {
        Run r{"deep-scatter", base(), ", \"quality\": " + std::to_string(q)};
        r.o.quality = q;
        runs.push_back(r);
    }
    for (float tol : {0.0f, 0.005f, 0.02f, 0.1f, 1.0f}) {
        Run r{"deep-scatter-tolerance", base(), ""};
        r.o.valueTolerance = tol;
        char buf[64];
        std::snprintf(buf, sizeof buf, ", \"quality\": 8, \"value_tolerance\": %g", double(tol));
        r.extra = buf;
        runs.push_back(r);
    }
    {
        Run r{"deep-no-stacks", base(), ", \"quality\": 8"};
        r.o.stackTolerancePx = 0;
        runs.push_back(r);
    }
    if (thickVolumes) {
        // The slicing's accuracy trade: steps of 0.5 px everywhere (ratio 0) or a fraction of
        // the CoC where that is larger.
        for (float ratio : {0.0f, 0.125f, 0.25f, 1.0f / 3.0f, 0.5f}) {
            Run r{"deep-slice-ratio", base(), ""};
            r.o.volumeSliceRatio = ratio;
            char buf[64];
            std::snprintf(buf, sizeof buf, ", \"quality\": 8, \"slice_ratio\": %.3g", double(ratio));
            r.extra = buf;
            runs.push_back(r);
        }
        Run r{"deep-no-slices", base(), ", \"quality\": 8"};
        r.o.volumeSlicePx = 0;
        runs.push_back(r);
    }
    if (args.shortRuns) // a large input: the default scatter and the unsliced defocus
        runs.erase(std::remove_if(runs.begin(), runs.end(),
                                  [](const Run& r) {
                                      return !(r.method == "deep-scatter" && r.o.quality == 8) &&
                                             r.method != "deep-no-slices";
                                  }),
                   runs.end());
    deep::FlatImage best;
    for (const Run& r : runs) {
        deep::DefocusStats st;
        const deep::FlatImage out =
            timed([&] { return deep::defocusFlat(pin, cam, r.o, fo, &st); }, wall, cpu);
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      ", \"value_tolerance_used\": %g, \"locked\": %llu, \"volume_pieces\": %llu",
                      double(r.o.valueTolerance), (unsigned long long)st.lockedSamples,
                      (unsigned long long)st.volumePieces);
        report(r.method, r.extra + buf, out, wall, cpu, (long long)st.outputSamples);
        if (r.method == "deep-scatter" && r.o.quality == 8) best = out;
    }

    if (!args.pngDir.empty()) {
        const deep::FlatImage pinRgba = rgba(pinFlat);
        const deep::FlatImage eDeep = errorImage(best, truth, 4),
                              eSliced = errorImage(slicedN, truth, 4);
        writeMosaic(args.pngDir + "/defocus-" + args.label + ".png",
                    {{&truth, &best, &slicedN}, {&pinRgba, &eDeep, &eSliced}});
        if (args.crop[2] > 0)
            writeMosaic(args.pngDir + "/defocus-" + args.label + "-edge.png",
                        {{&truth, &best, &slicedN, &sliced}}, 3, args.crop);
    }
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "bench_defocus: %s\n", e.what());
    return 1;
}
