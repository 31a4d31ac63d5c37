// deeprender --quality: the settings each preset stands for (measured in docs/results/trades.md).
// final is today's default in every knob; draft and preview trade accuracy for time.
#pragma once

#include "quality.h"

#include <string>

namespace deeprender_quality {

struct Preset {
    int samples;         ///< --samples
    int aoSamples;       ///< --ao-samples (0: 64 a pixel over the camera samples)
    const char* shadows; ///< --shadows
    int shadowMapResolution;
    const char* volumeMethod;
    int volumeSteps;
    float depthTolerance; ///< --depth-tolerance (-1: the recommended collapse's own)
};

inline Preset preset(const std::string& name) {
    if (name == "draft") return {4, 1, "map", 256, "march", 8, 0.05f};
    if (name == "preview") return {16, 1, "ray", 1024, "analytic", 100, -1.0f};
    return {64, 0, "ray", 1024, "analytic", 100, -1.0f}; // final: the defaults
}

/// Fills the options `app` was not given from `name`'s preset ("" changes nothing).
template <class Options>
void apply(const CLI::App& app, const std::string& name, Options& o) {
    if (name.empty()) return;
    const Preset p = preset(name);
    using deeptools::presetUnlessGiven;
    presetUnlessGiven(app, "--samples", o.samples, p.samples);
    presetUnlessGiven(app, "--ao-samples", o.aoSamples, p.aoSamples);
    presetUnlessGiven(app, "--shadows", o.shadows, p.shadows);
    presetUnlessGiven(app, "--shadow-map-res", o.shadowMapResolution, p.shadowMapResolution);
    presetUnlessGiven(app, "--volume-method", o.volumeMethod, p.volumeMethod);
    presetUnlessGiven(app, "--volume-steps", o.volumeSteps, p.volumeSteps);
    if (o.collapse != "exact") // the exact collapse has no tolerance to widen
        presetUnlessGiven(app, "--depth-tolerance", o.depthTolerance, p.depthTolerance);
}

} // namespace deeprender_quality
