// Prints a 64-bit FNV-1a digest of flatten()'s output bits for many inputs and options, one line
// each, so that a change meant to be a pure speed-up can be checked bit for bit:
//   bench_flatten_digest > before.txt; (change, rebuild); bench_flatten_digest | diff before.txt -
#include "flatten_inputs.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace {

std::uint64_t digest(const deep::FlatImage& image, const deep::FlattenStats& stats) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    auto add = [&](const void* data, std::size_t n) {
        const auto* b = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ULL;
    };
    for (int c = 0; c < image.channelCount(); ++c) {
        add(image.channelNames()[std::size_t(c)].data(),
            image.channelNames()[std::size_t(c)].size());
        add(image.plane(c), image.pixelCount() * sizeof(float));
    }
    const std::size_t counts[] = {stats.samples, stats.nonFiniteValues, stats.alphaClamped,
                                  stats.badDepths};
    add(counts, sizeof counts);
    return h;
}

struct Config {
    std::string name;
    deep::FlattenOptions options;
};

std::vector<Config> configs(bool edgeCases) {
    std::vector<Config> all;
    auto add = [&](const std::string& name, auto&& edit) {
        Config c{name, {}};
        edit(c.options);
        all.push_back(c);
    };
    add("analytic", [](deep::FlattenOptions&) {});
    add("analytic_t1", [](deep::FlattenOptions& o) { o.threads = 1; });
    add("numeric4", [](deep::FlattenOptions& o) { o.mode = deep::FlattenMode::Numeric; });
    add("numeric1",
        [](deep::FlattenOptions& o) { o.mode = deep::FlattenMode::Numeric, o.steps = 1; });
    add("nodepth", [](deep::FlattenOptions& o) { o.depth = false; });
    add("legacy", [](deep::FlattenOptions& o) { o.legacy = true; });
    add("gaussian", [](deep::FlattenOptions& o) { o.filter = deep::PixelFilter::Gaussian; });
    add("mitchell", [](deep::FlattenOptions& o) { o.filter = deep::PixelFilter::Mitchell; });
    add("blackman_harris2", [](deep::FlattenOptions& o) {
        o.filter = deep::PixelFilter::BlackmanHarris;
        o.filterWidth = 2.0f;
    });
    add("box_wide", [](deep::FlattenOptions& o) { o.filterWidth = 2.0f; });
    if (edgeCases) {
        add("channels_id", [](deep::FlattenOptions& o) { o.channels = {"id", "R", "A"}; });
        add("channels_ar", [](deep::FlattenOptions& o) { o.channels = {"AR", "G", "R"}; });
    }
    return all;
}

} // namespace

int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    struct Named {
        std::string name;
        deep::DeepImage image;
    };
    std::vector<Named> inputs;
    const char* files[] = {"openexr-images/LeftView_Trunks.exr",
                           "openexr-images/LowResLeftView_Balls.exr",
                           "openexr-images/LowResLeftView_Leaves.exr",
                           "openexr-images/LowResLeftView_Trunks.exr",
                           "exrflatten/sample1.exr",
                           "exrflatten/sample2.exr",
                           "exrflatten/sample3a.exr",
                           "openexr/11.deep.exr",
                           "openexr/42.deep.exr",
                           "openexr/64.deep.exr",
                           "openexr/multivariate.deep.exr",
                           "openexr/objectid.deep.exr",
                           "oiio/testsuite_oiiotool-deep_src_deepalpha.exr",
                           "opendcx/dcx_random.exr",
                           "opendcx/dcx_intersection.exr",
                           "opendcx/dcx_matte.exr",
                           "opendcx/dcx_volume_surface.exr",
                           "opendcx/dcx_paper_caseA.exr"};
    for (const char* f : files) {
        const fs::path p = fs::path(DEEP_SHARED_DATA) / f;
        if (quick && std::strstr(f, "LeftView")) continue;
        if (fs::exists(p))
            inputs.push_back({p.filename().string(), deep::readDeepImage(p.string())});
    }
    const int w = quick ? 256 : 1024, h = quick ? 144 : 576;
    for (bench::Scene s : bench::allScenes())
        inputs.push_back({"gen_" + bench::sceneName(s), bench::makeScene(s, w, h)});
    inputs.push_back({"accuracy", bench::makeAccuracySet(128, 128)});
    inputs.push_back({"edge_cases", bench::makeEdgeCaseSet(97, 61)});

    for (const Named& in : inputs) {
        for (const Config& c : configs(in.name == "edge_cases")) {
            deep::FlattenStats stats;
            const deep::FlatImage out = deep::flatten(in.image, c.options, &stats);
            std::printf("%-40s %-18s %016llx\n", in.name.c_str(), c.name.c_str(),
                        static_cast<unsigned long long>(digest(out, stats)));
            std::fflush(stdout);
        }
    }
    return 0;
}
