// deeprender: render a JSON scene to a deep OpenEXR image whose samples carry 8x8 subpixel masks.
#include "atomic_output.h"
#include "cli.h"
#include "flat_output.h"
#include "quality_preset.h"

#include "render.h"
#include "scene_json.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <cstdio>
#include <sstream>

namespace {

struct Options {
    std::string scene, output, preview, flat, mode = "ray", crop, resolution, aovs,
                                              collapse = "recommended", compression = "zips";
    int samples = 64, tileSize = 32, maxHits = 256, aoSamples = 0, hbaoDirections = 8,
        hbaoSteps = 8, maxSamples = 0;
    std::string ao = "ray", shadows = "ray", volumeMethod = "analytic";
    int volumeSteps = 100;
    float volumeDepthRatio = 0;
    int shadowMapResolution = 1024;
    float shadowBias = 0.005f;
    float hbaoBias = 10.0f;
    bool hbaoNoBlur = false, hbaoHalf = false, noVolumeGrid = false;
    int hbaoTexels = 1;                // HBAO buffer texels a pixel side
    float specularWidening = 1.0f / 6; // reyes specular anti-aliasing
    std::string specularFilter = "sample";
    std::string indirect = "scene", envDiffuse = "scene";
    int vpls = 0, indirectSamples = 256, envRays = 256, vplShadowMapResolution = 64,
        vplCompensate = 0;
    std::string vplShadows = "ray";
    float vplClamp = -1, vplShadowBias = 0.05f;
    float shadingRate = 1.0f, depthTolerance = -1.0f, normalTolerance = -1.0f,
          colorTolerance = -1.0f; // < 0: not given
    std::uint32_t seed = 0;
    bool half = false;
    std::string quality; // "": no preset
    deeptools::CommonOptions common;
};

deep::Box2i parseCrop(const std::string& s) {
    int v[4];
    char extra;
    std::istringstream in(s);
    char c1 = 0, c2 = 0, c3 = 0;
    if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2] >> c3 >> v[3]) || c1 != ',' || c2 != ',' ||
        c3 != ',' || (in >> extra))
        throw deep::Error("--crop: expected X0,Y0,X1,Y1 (inclusive pixel corners), got \"" + s +
                          "\"");
    return {Imath::V2i(v[0], v[1]), Imath::V2i(v[2], v[3])};
}

} // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{
        "Render a JSON scene to a deep OpenEXR image with 8x8 subpixel masks, hard-surface and\n"
        "matte flags: Embree ray tracing (every hit along each camera ray) or micropolygons.",
        "deeprender"};
    deeptools::setUpApp(app, "deeprender samples/scenes/intersection.json -o out/intersection.exr "
                             "--preview out/intersection.png\n  "
                             "deeprender samples/scenes/everything.json -o draft.exr "
                             "--quality draft --samples 16");
    app.add_option("scene", o.scene, "Scene file (JSON, see docs/renderer.md)")->required();
    app.add_option("-o,--output", o.output, "Deep OpenEXR output");
    deeptools::addQualityOption(
        app, o.quality,
        "draft: --samples 4 --ao-samples 1 --shadows map --shadow-map-res "
        "256 --volume-method march --volume-steps 8 --depth-tolerance 0.05; "
        "preview: --samples 16 --ao-samples 1; final: the defaults; options "
        "given override it; docs/results/trades.md");
    app.add_option("--mode", o.mode, "Visibility: ray (Embree) or reyes (micropolygons)")
        ->check(CLI::IsMember({"ray", "reyes"}));
    app.add_option("--samples", o.samples,
                   "Camera samples a pixel: 64 (one per subpixel), 16, 4 or 1")
        ->check(CLI::IsMember({1, 4, 16, 64}));
    app.add_option("--shading-rate", o.shadingRate, "reyes: micropolygon area in pixels")
        ->check(CLI::Range(0.01f, 1024.0f));
    app.add_option("--seed", o.seed,
                   "Jitter seed (the output depends only on the scene and the seed)");
    app.add_option("--resolution", o.resolution,
                   "Override the camera's resolution, WIDTHxHEIGHT (same field of view)");
    app.add_option("--crop", o.crop,
                   "Render only pixels X0,Y0,X1,Y1 (inclusive), e.g. one tile of a farm job");
    app.add_option("--aov", o.aovs,
                   "Extra channels, comma-separated: id, N, P, diffuse, specular, emission, "
                   "albedo, ao, volume, indirect");
    app.add_option("--collapse", o.collapse,
                   "Hit collapsing: recommended (default) or exact (see docs/collapse.md)")
        ->check(CLI::IsMember({"recommended", "exact"}));
    app.add_option(
           "--depth-tolerance", o.depthTolerance,
           "recommended collapse: merge hits within this fraction of their depth (default 0.01)")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option("--normal-tolerance", o.normalTolerance,
                   "recommended collapse: merge hits whose normals are within this angle, degrees")
        ->check(CLI::Range(0.0f, 180.0f));
    app.add_option("--color-tolerance", o.colorTolerance,
                   "Collapse: hits merge only where every premultiplied colour channel is within "
                   "this of the others' (absolute, per channel; default: colour is averaged)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--max-samples", o.maxSamples,
                   "Collapse: at most K samples a pixel (0, the default: no limit; "
                   "docs/collapse.md)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--max-hits", o.maxHits, "Hits kept along one ray (the nearest)")
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--tile-size", o.tileSize, "Pixels a tile side")->check(CLI::Range(1, 4096));
    app.add_option("--compression", o.compression, "Deep EXR compression: none, rle, zips")
        ->check(CLI::IsMember({"none", "rle", "zips"}));
    app.add_option("--ao", o.ao,
                   "Ambient occlusion (when the scene enables it): ray (traced), hbao (screen "
                   "space) or off")
        ->check(CLI::IsMember({"ray", "hbao", "off"}));
    app.add_option("--ao-samples", o.aoSamples,
                   "Ray-traced AO: rays a shading point (0 = 64 a pixel)")
        ->check(CLI::Range(0, 4096));
    app.add_option("--hbao-directions", o.hbaoDirections, "HBAO: directions")
        ->check(CLI::Range(1, 64));
    app.add_option("--hbao-steps", o.hbaoSteps, "HBAO: steps a direction")
        ->check(CLI::Range(1, 256));
    app.add_option("--hbao-bias", o.hbaoBias, "HBAO: angle bias, degrees")
        ->check(CLI::Range(0.0f, 60.0f));
    app.add_flag("--hbao-no-blur", o.hbaoNoBlur, "HBAO: skip the cross-bilateral blur");
    app.add_flag("--hbao-half", o.hbaoHalf, "HBAO: 4x4 texels a pixel (= --hbao-texels 4)");
    // HBAO buffer resolution.
    app.add_option("--hbao-texels", o.hbaoTexels,
                   "HBAO: buffer texels a pixel side: 1 (pixel resolution, the default), 2 or 4")
        ->check(CLI::IsMember({1, 2, 4}));
    // reyes specular anti-aliasing.
    app.add_option("--specular-aa", o.specularWidening,
                   "reyes: widen specular lobes by this times the squared normal angle a "
                   "micropolygon spans (0 = off; with the sample and footprint filters, the "
                   "environment's lobe only)")
        ->check(CLI::Range(0.0f, 100.0f));
    app.add_option("--specular-filter", o.specularFilter,
                   "reyes: lights' specular lobe shaded at every camera sample (sample, the "
                   "default: converges to ray mode), widened at the vertices (widen) or averaged "
                   "over each vertex's normals (footprint)")
        ->check(CLI::IsMember({"widen", "footprint", "sample"}));
    app.add_option("--shadows", o.shadows,
                   "Light visibility: ray (Embree shadow rays) or map (shadow maps)")
        ->check(CLI::IsMember({"ray", "map"}));
    app.add_option("--shadow-map-res", o.shadowMapResolution, "Shadow maps: texels a side")
        ->check(CLI::Range(16, 16384));
    app.add_option("--shadow-bias", o.shadowBias,
                   "Shadow maps: depth bias, a fraction of the distance to the light")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option("--indirect", o.indirect,
                   "Bounced light: scene (VPLs when the scene's \"indirect\" is on, the default), "
                   "vpl, path (one bounce path traced, the reference) or off")
        ->check(CLI::IsMember({"scene", "vpl", "path", "off"}));
    app.add_option("--vpls", o.vpls, "VPL paths a light (0 = the scene's, default 256)")
        ->check(CLI::Range(0, 1 << 20));
    app.add_option("--vpl-clamp", o.vplClamp,
                   "VPL distances below this count as this, scene units (default: the scene's, "
                   "0.1)")
        ->check(CLI::Range(0.0f, 1e12f));
    app.add_option("--vpl-compensate", o.vplCompensate,
                   "Return the energy the VPL clamp removes with N short path-traced rays a "
                   "shading point (0, the default: not returned)")
        ->check(CLI::Range(0, 1 << 20));
    app.add_option("--vpl-shadows", o.vplShadows,
                   "VPL visibility: ray (shadow rays, the default) or map (a cube shadow map a "
                   "VPL)")
        ->check(CLI::IsMember({"ray", "map"}));
    app.add_option("--vpl-shadow-map-res", o.vplShadowMapResolution,
                   "VPL shadow maps: texels a cube-face side")
        ->check(CLI::Range(2, 4096));
    app.add_option("--vpl-shadow-bias", o.vplShadowBias,
                   "VPL shadow maps: depth bias, a fraction of the distance to the VPL (0.05)")
        ->check(CLI::Range(0.0f, 1.0f));
    app.add_option("--indirect-samples", o.indirectSamples,
                   "--indirect path: cosine-weighted rays a shading point")
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--env-diffuse", o.envDiffuse,
                   "Environment's diffuse term: scene (the default: map unless the scene says "
                   "sh), map (cosine-convolved), sh (spherical harmonics, order 2) or ray")
        ->check(CLI::IsMember({"scene", "map", "sh", "ray"}));
    app.add_option("--env-rays", o.envRays, "--env-diffuse ray: directions a shading point")
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--volume-method", o.volumeMethod,
                   "Media (scene \"media\"): analytic (default), hybrid or march")
        ->check(CLI::IsMember({"analytic", "hybrid", "march"}));
    app.add_option("--volume-steps", o.volumeSteps, "Media: ray-marching steps (march, hybrid)")
        ->check(CLI::Range(1, 1000000));
    app.add_option("--volume-depth-ratio", o.volumeDepthRatio,
                   "Media: also cut volume samples at the depths (1 + R)^k, so none spans more "
                   "than a factor 1 + R in depth and the light's fall-off along a ray is kept "
                   "for a later defocus or merge (0, the default: off; 0.1 in docs/defocus.md)")
        ->check(CLI::Range(0.0f, 100.0f));
    app.add_flag("--no-volume-grid", o.noVolumeGrid,
                 "Media: keep every ray's own volume segments (default: one depth grid a pixel, "
                 "merged by the collapse; the exact collapse never uses it)");
    app.add_flag("--half", o.half, "Store R, G, B, A as half floats (default float)");
    app.add_option("--preview", o.preview,
                   "Also write the deep image flattened (box filter) to this PNG/EXR");
    app.add_option("--flat", o.flat,
                   "Also render the conventional box-filtered image (ray mode) to this file");
    deeptools::addCommonOptions(app, o.common, true, true);

    return deeptools::runTool(app, argc, argv, &o.common, [&] {
        deeprender_quality::apply(app, o.quality, o);
        if (o.output.empty() && o.flat.empty())
            throw CLI::ValidationError("give -o OUT.exr and/or --flat FLAT");
        for (const std::string* out : {&o.output, &o.preview, &o.flat})
            if (!out->empty()) deeptools::checkOutput(*out, {o.scene}, o.common.force);
        render::Scene scene = render::loadScene(o.scene);
        if (!o.resolution.empty()) {
            int w = 0, h = 0;
            char x = 0, extra = 0;
            if (std::sscanf(o.resolution.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 ||
                x != 'x' || w < 1 || h < 1 || w > 65536 || h > 65536)
                throw deep::Error("--resolution: expected WIDTHxHEIGHT, got \"" + o.resolution +
                                  "\"");
            scene.camera.width = w;
            scene.camera.height = h;
        }

        render::RenderOptions ro;
        ro.mode =
            o.mode == "reyes" ? render::VisibilityMode::Micropolygon : render::VisibilityMode::Ray;
        ro.samplesPerPixel = o.samples;
        ro.shadingRate = o.shadingRate;
        ro.specularWidening = o.specularWidening;
        ro.specularFilter = o.specularFilter == "footprint" ? render::SpecularFilter::Footprint
                            : o.specularFilter == "sample"  ? render::SpecularFilter::PerSample
                                                            : render::SpecularFilter::Widen;
        ro.seed = o.seed;
        ro.tileSize = o.tileSize;
        if (!o.crop.empty()) ro.crop = parseCrop(o.crop);
        ro.aovs = render::parseAovs(o.aovs);
        ro.halfColor = o.half;
        ro.maxHitsPerRay = std::size_t(o.maxHits);
        ro.collapse = o.collapse == "exact" ? render::RenderOptions::exactCollapse()
                                            : render::RenderOptions::defaultCollapse();
        if (o.depthTolerance >= 0.0f) ro.collapse.depthTolerance = o.depthTolerance;
        if (o.normalTolerance >= 0.0f) ro.collapse.normalTolerance = o.normalTolerance;
        if (o.colorTolerance >= 0.0f) ro.collapse.colorTolerance = o.colorTolerance;
        ro.collapse.maxSamples = o.maxSamples;
        ro.shading.ao = o.ao == "hbao"  ? render::AoMethod::Hbao
                        : o.ao == "off" ? render::AoMethod::Off
                                        : render::AoMethod::Ray;
        ro.shading.aoSamples = o.aoSamples;
        ro.volume.method = o.volumeMethod == "march"    ? render::VolumeMethod::RayMarch
                           : o.volumeMethod == "hybrid" ? render::VolumeMethod::Hybrid
                                                        : render::VolumeMethod::Analytic;
        ro.volume.steps = o.volumeSteps;
        ro.volume.depthRatio = o.volumeDepthRatio;
        ro.volumeGrid = !o.noVolumeGrid;
        ro.shading.shadows =
            o.shadows == "map" ? render::ShadowMethod::Map : render::ShadowMethod::Ray;
        ro.shading.shadowMapResolution = o.shadowMapResolution;
        ro.shading.shadowBias = o.shadowBias;
        ro.shading.indirect = o.indirect == "vpl"    ? render::IndirectMethod::Vpl
                              : o.indirect == "path" ? render::IndirectMethod::PathTraced
                              : o.indirect == "off"  ? render::IndirectMethod::Off
                                                     : render::IndirectMethod::Scene;
        ro.shading.vplPaths = o.vpls;
        ro.shading.vplClamp = o.vplClamp;
        ro.shading.vplCompensationRays = o.vplCompensate;
        ro.shading.vplShadows =
            o.vplShadows == "map" ? render::ShadowMethod::Map : render::ShadowMethod::Ray;
        ro.shading.vplShadowMapResolution = o.vplShadowMapResolution;
        ro.shading.vplShadowBias = o.vplShadowBias;
        ro.shading.indirectSamples = o.indirectSamples;
        ro.shading.environmentDiffuse =
            o.envDiffuse == "map"   ? render::EnvironmentDiffuseMethod::Map
            : o.envDiffuse == "sh"  ? render::EnvironmentDiffuseMethod::Sh
            : o.envDiffuse == "ray" ? render::EnvironmentDiffuseMethod::Ray
                                    : render::EnvironmentDiffuseMethod::Scene;
        ro.shading.environmentRays = o.envRays;
        ro.hbao.directions = o.hbaoDirections;
        ro.hbao.steps = o.hbaoSteps;
        ro.hbao.angleBiasDegrees = o.hbaoBias;
        ro.hbao.blur = !o.hbaoNoBlur;
        ro.hbao.texelsPerPixel = o.hbaoHalf ? 4 : o.hbaoTexels;
        ro.threads = o.common.threads;
        const deep::Box2i window = render::renderWindow(scene, ro);
        const std::string size = std::to_string(window.max.x - window.min.x + 1) + "x" +
                                 std::to_string(window.max.y - window.min.y + 1);

        if (!o.output.empty()) {
            const int w = window.max.x - window.min.x + 1, h = window.max.y - window.min.y + 1;
            const std::size_t tiles = std::size_t((w + o.tileSize - 1) / o.tileSize) *
                                      std::size_t((h + o.tileSize - 1) / o.tileSize);
            deeptools::Progress progress("deeprender " + o.mode, tiles, o.common.quiet);
            ro.progress = [&](std::size_t, std::size_t) { progress.advance(); };
            render::RenderStats stats;
            const deep::DeepImage image = render::renderDeep(scene, ro, &stats);
            progress.finish();
            deep::WriteOptions wo;
            wo.compression = deep::parseCompression(o.compression);
            wo.threads = o.common.threads;
            deeptools::writeAtomically(
                o.output, [&](const std::string& temp) { deep::writeDeepImage(temp, image, wo); });
            if (!o.common.quiet) {
                const double secs = stats.renderSeconds;
                if (ro.mode == render::VisibilityMode::Ray)
                    std::fprintf(stderr,
                                 "deeprender: %s, %d samples/pixel: %.3g M rays, %.3g M hits in "
                                 "%.2f s (%.3g M rays/s; setup %.2f s)\n",
                                 size.c_str(), o.samples, stats.rays * 1e-6, stats.hits * 1e-6,
                                 secs, stats.rays * 1e-6 / secs, stats.setupSeconds);
                else
                    std::fprintf(
                        stderr,
                        "deeprender: %s, %d samples/pixel: %.3g M micropolygons (%.3g M diced), "
                        "%.3g M hits in %.2f s (%.3g M micropolygons/s; split %.2f s)\n",
                        size.c_str(), o.samples, stats.micropolygons * 1e-6,
                        stats.dicedMicropolygons * 1e-6, stats.hits * 1e-6, secs,
                        stats.micropolygons * 1e-6 / secs, stats.setupSeconds);
                std::fprintf(stderr,
                             "deeprender: %s: %llu deep samples (%.2f a pixel) from %llu hits\n",
                             o.output.c_str(), (unsigned long long)stats.samples,
                             double(stats.samples) / double(image.pixelCount()),
                             (unsigned long long)stats.collapse.inputSamples);
                if (stats.truncatedRays)
                    std::fprintf(stderr,
                                 "deeprender: warning: %llu ray(s) met more than %d surfaces; the "
                                 "nearest %d were kept\n",
                                 (unsigned long long)stats.truncatedRays, o.maxHits, o.maxHits);
            }
            if (!o.preview.empty()) {
                deep::FlattenOptions fo;
                fo.threads = o.common.threads;
                fo.depth = !deeptools::isDisplayFormat(o.preview);
                const deep::FlatImage flat = deep::flatten(image, fo);
                deeptools::writeAtomically(o.preview, [&](const std::string& temp) {
                    deeptools::writeFlatImage(temp, flat, {});
                });
            }
        }
        if (!o.flat.empty()) {
            render::RenderOptions fo = ro;
            fo.progress = nullptr;
            render::RenderStats stats;
            const deep::FlatImage flat = render::renderFlat(scene, fo, &stats);
            deeptools::writeAtomically(o.flat, [&](const std::string& temp) {
                deeptools::writeFlatImage(temp, flat, {});
            });
            if (!o.common.quiet)
                std::fprintf(stderr,
                             "deeprender: %s: conventional %d-sample box-filtered render, %.3g M "
                             "rays in %.2f s\n",
                             o.flat.c_str(), o.samples, stats.rays * 1e-6, stats.renderSeconds);
        }
        return 0;
    });
}
